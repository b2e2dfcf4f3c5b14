// The colour config (lib/color.cpp): names, roles and luminance weights.
#include "hdrfilm/color.h"
#include "util.h"

#include <gtest/gtest.h>

using namespace hdrfilm;
using namespace hdrfilm_test;

TEST(Color, LuminanceWeightsFromTheConfig)
{
    float w[3];
    std::string err;
    ASSERT_TRUE(test_config().luminance_weights("lin_rec709", w, err)) << err;
    EXPECT_NEAR(w[0], 0.212671f, 1e-6);
    EXPECT_NEAR(w[1], 0.715160f, 1e-6);
    EXPECT_NEAR(w[2], 0.072169f, 1e-6);
    ASSERT_TRUE(test_config().luminance_weights("CIE-XYZ-D65", w, err)) << err;
    EXPECT_NEAR(w[0], 0.0f, 1e-7);
    EXPECT_NEAR(w[1], 1.0f, 1e-7);
    EXPECT_NEAR(w[2], 0.0f, 1e-7);
    for (const char* cs : {"lin_rec2020", "lin_p3d65", "ACEScg", "ACES2065-1"}) {
        ASSERT_TRUE(test_config().luminance_weights(cs, w, err)) << err;
        EXPECT_NEAR(w[0] + w[1] + w[2], 1.0f, 1e-4) << cs;  // D65 white has Y = 1
    }
    EXPECT_EQ(test_config().find("linear"), "lin_rec709");
    EXPECT_EQ(test_config().find("scene_linear"), "lin_rec709");
    EXPECT_EQ(test_config().find("nope"), "");
}
