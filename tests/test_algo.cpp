// prep() (lib/algo.cpp): the checks and set-up every image algorithm shares.
#include "hdrfilm/algo.h"
#include "util.h"

#include <gtest/gtest.h>

using namespace hdrfilm;
using namespace hdrfilm_test;

TEST(Prep, RefusesWhatNoAlgorithmCanUse)
{
    OIIO::ImageBuf dst, none;
    OIIO::ROI roi;
    EXPECT_FALSE(prep(dst, none, roi, 3, "algo"));
    EXPECT_EQ(dst.geterror(), "algo: no source image");
    OIIO::ImageBuf half(OIIO::ImageSpec(4, 2, 3, OIIO::TypeHalf));
    EXPECT_FALSE(prep(dst, half, roi, 3, "algo"));
    EXPECT_EQ(dst.geterror(), "algo: needs float pixels in memory (has half)");
    OIIO::ImageBuf two(OIIO::ImageSpec(4, 2, 2, OIIO::TypeFloat));
    EXPECT_FALSE(prep(dst, two, roi, 3, "algo"));
    EXPECT_EQ(dst.geterror(), "algo: needs 3 colour channels, has 2");
}

TEST(Prep, RoiDefaultsToTheImageAndIsClippedToIt)
{
    OIIO::ImageBuf src = make_image(8, 4, 4, [](int x, int y, int c) { return float(x + 10 * y + 100 * c); });
    OIIO::ImageBuf dst;
    OIIO::ROI roi;
    ASSERT_TRUE(prep(dst, src, roi, 3, "algo"));
    EXPECT_EQ(roi, src.roi());
    roi = OIIO::ROI(6, 20, -3, 2, 0, 1, 1, 2);  // partly outside, one channel
    ASSERT_TRUE(prep(dst, src, roi, 3, "algo"));
    EXPECT_EQ(roi, OIIO::ROI(6, 8, 0, 2, 0, 1, 0, 4));
}

TEST(Prep, DestinationIsACopyUnlessInPlace)
{
    OIIO::ImageBuf src = make_image(5, 3, 3, [](int x, int y, int c) { return float(x - y + c); });
    src.specmod().attribute("hdrfilm:Test", 7);
    OIIO::ImageBuf dst;
    OIIO::ROI roi;
    ASSERT_TRUE(prep(dst, src, roi, 3, "algo"));
    EXPECT_EQ(dst.spec().get_int_attribute("hdrfilm:Test"), 7);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 5; ++x)
            for (int c = 0; c < 3; ++c)
                ASSERT_EQ(px(dst, x, y, c), px(src, x, y, c));
    // In place: nothing moves.
    const void* pixels = src.localpixels();
    ASSERT_TRUE(prep(src, src, roi, 3, "algo"));
    EXPECT_EQ(src.localpixels(), pixels);
    // kPrepWritesAll over the whole image: the size and metadata, and an
    // already fitting destination keeps its buffer.
    OIIO::ImageBuf fit(src.spec());
    const void* fit_pixels = fit.localpixels();
    ASSERT_TRUE(prep(fit, src, roi, 3, "algo", kPrepWritesAll));
    EXPECT_EQ(fit.localpixels(), fit_pixels);
    EXPECT_EQ(fit.spec().get_int_attribute("hdrfilm:Test"), 7);
    // ... but not over part of it: outside the region dst must be src.
    OIIO::ROI part(0, 2, 0, 1);
    OIIO::ImageBuf d2;
    ASSERT_TRUE(prep(d2, src, part, 3, "algo", kPrepWritesAll));
    EXPECT_EQ(px(d2, 4, 2, 1), px(src, 4, 2, 1));
}
