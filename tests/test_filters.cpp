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

namespace {

std::unique_ptr<Filter> make_with(const char* name, double width, void (*set)(FilterParams&))
{
    FilterParams p;
    p.name = name;
    p.xwidth = p.ywidth = width;
    set(p);
    std::string err;
    auto f = Filter::create(p, err);
    EXPECT_TRUE(f) << err;
    return f;
}

}  // namespace

TEST(Filters, ParametersShapeTheFilters)
{
    // Each filter against a form written independently of lib/filters.cpp,
    // with its parameters away from their defaults.
    // Mitchell-Netravali's B and C: the cubic B-spline (B = 1, C = 0) and
    // Catmull-Rom (B = 0, C = 1/2) in their textbook forms, pbrt's t = |2x/w|.
    auto bspline = make_with("mitchell", 2, [](FilterParams& p) { p.B = 1, p.C = 0; });
    auto catrom = make_with("mitchell", 2, [](FilterParams& p) { p.B = 0, p.C = 0.5; });
    for (double x = -2.1; x <= 2.1; x += 0.0625) {
        const double t = std::abs(x);  // w = 2: t = |x|
        const double bs = t < 1 ? (3 * t * t * t - 6 * t * t + 4) / 6 : t < 2 ? (2 - t) * (2 - t) * (2 - t) / 6 : 0;
        const double cr = t < 1   ? 1.5 * t * t * t - 2.5 * t * t + 1
                          : t < 2 ? -0.5 * t * t * t + 2.5 * t * t - 4 * t + 2
                                  : 0;
        EXPECT_NEAR(bspline->fx(x), bs, 1e-12) << x;
        EXPECT_NEAR(catrom->fy(x), cr, 1e-12) << x;
    }
    // Gaussian's alpha: f(x) + e^(-alpha w^2) = e^(-alpha x^2).
    for (double alpha : {0.5, 3.0}) {
        auto g = make_with("gaussian", 1.5, alpha == 0.5 ? +[](FilterParams& p) { p.alpha = 0.5; }
                                                         : +[](FilterParams& p) { p.alpha = 3; });
        for (double x : {0.0, 0.4, 1.1})
            EXPECT_NEAR(g->fx(x) + std::exp(-alpha * 2.25), std::exp(-alpha * x * x), 1e-12) << alpha;
    }
    // tau: values from Python's math module, sinc(x) = sin(pi x) / (pi x):
    // pbrt-v3's lanczos sinc(x) sinc(x / tau) (radius 4), and pbrt-v1's sinc,
    // sinc(u tau) sinc(u) on u = |x| / w.
    struct V { double x, want; };
    auto lz2 = make_with("lanczos", 4, [](FilterParams& p) { p.tau = 2; });
    for (V v : {V{0.3, 0.8269745611497621}, V{0.5, 0.5731591682507563}, V{1.3, -0.0864334949910196},
                V{2.5, -0.02292636673003025}})
        EXPECT_NEAR(lz2->fx(v.x), v.want, 1e-12) << v.x;
    auto lz3 = make("lanczos");  // tau 3
    for (V v : {V{0.3, 0.8443431970194815}, V{1.3, -0.14233012910682616}, V{2.5, 0.024317084074161062}})
        EXPECT_NEAR(lz3->fx(v.x), v.want, 1e-12) << v.x;
    auto s3 = make("sinc");  // tau 3, w 4
    for (V v : {V{0.3, 0.9103033533045091}, V{1.0, 0.27018982304623407}, V{2.2, -0.09825494842899143},
                V{3.5, 0.015596167843558}})
        EXPECT_NEAR(s3->fx(v.x), v.want, 1e-12) << v.x;
    auto s2 = make_with("sinc", 3, [](FilterParams& p) { p.tau = 2; });
    for (V v : {V{0.3, 0.9201768612999938}, V{1.0, 0.34195899479289005}, V{2.2, -0.069623397755159},
                V{3.5, 0.0}})
        EXPECT_NEAR(s2->fy(v.x), v.want, 1e-12) << v.x;
}
