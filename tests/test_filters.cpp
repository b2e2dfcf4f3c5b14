// hdrfilter's reconstruction filters: pbrt's defaults and shapes.
#include "hdrfilm/filters.h"
#include "film_util.h"
#include "util.h"

using namespace hdrfilm;
using namespace hdrfilm_test;

TEST(Filters, DefaultsAndShapes)
{
    EXPECT_EQ(make("box")->xwidth(), 0.5);
    EXPECT_EQ(make("mitchell")->xwidth(), 2);
    EXPECT_EQ(make("sinc")->xwidth(), 4);
    // mitchell at t = 0: (6 - 2B)/6; zero crossings of pbrt-v3 lanczos at integers.
    EXPECT_NEAR(make("mitchell")->fx(0), (6 - 2.0 / 3) / 6, 1e-12);
    EXPECT_NEAR(make("lanczos")->fx(1), 0, 1e-12);
    EXPECT_NEAR(make("lanczos")->fx(2), 0, 1e-12);
    EXPECT_NEAR(make("triangle")->fx(0.5), 1.5, 1e-12);
    EXPECT_NEAR(make("gaussian")->fx(2), 0, 1e-12);
    auto o = make("oiio:blackman-harris");
    EXPECT_GT(o->fx(0), 0);
    std::string err;
    FilterParams bad;
    bad.name = "oiio:nope";
    EXPECT_FALSE(Filter::create(bad, err));
    EXPECT_NE(err.find("blackman-harris"), std::string::npos);
}
