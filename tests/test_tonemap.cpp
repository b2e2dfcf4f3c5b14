// hdrtonemap: operators against independent evaluations of their formulas,
// invariants, hard inputs, exact-versus-fast, shot statistics.
#include "hdrfilm/nonfinite.h"
#include "hdrfilm/tonemap.h"
#include "util.h"

#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <cfloat>
#include <limits>

using namespace hdrfilm;
using namespace hdrfilm_test;

namespace {

const float kW709[3] = {0.212671f, 0.715160f, 0.072169f};
const ToneOp kAllOps[] = {ToneOp::Linear,       ToneOp::MaxWhite,  ToneOp::Contrast,
                          ToneOp::HighContrast, ToneOp::Nonlinear, ToneOp::Reinhard02,
                          ToneOp::Reinhard02Local, ToneOp::Drago03, ToneOp::Durand02,
                          ToneOp::Ward97};

// An HDR test scene: values spread over six decades, a little colour.
OIIO::ImageBuf scene(int w = 48, int h = 32)
{
    return make_image(w, h, 3, [](int x, int y, int c) {
        double e = -3 + 6 * hash01(x, y, 7);
        return float(std::pow(10.0, e) * (0.6 + 0.8 * hash01(x, y, c)));
    });
}

OIIO::ImageBuf run(const OIIO::ImageBuf& src, const ToneParams& p, const float* w = kW709)
{
    OIIO::ImageBuf img = src.copy(OIIO::TypeFloat);
    Luminance L = luminance(img, w);
    ToneStats s = compute_stats(L, p.common.scene_nits);
    EXPECT_TRUE(tonemap(img, img, p, w, &s));
    return img;
}

double Yr(const OIIO::ImageBuf& img, int x, int y)
{
    return std::max(0.0, 0.212671 * px(img, x, y, 0) + 0.715160 * px(img, x, y, 1)
                             + 0.072169 * px(img, x, y, 2));
}

// Independent: the log-average of absolute luminance, delta 1e-4 cd/m^2.
double log_average(const OIIO::ImageBuf& img, double K)
{
    double s = 0;
    const int w = img.spec().width, h = img.spec().height;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            s += std::log(1e-4 + K * Yr(img, x, y));
    return std::exp(s / (double(w) * h));
}

double max_Yr(const OIIO::ImageBuf& img)
{
    double m = 0;
    for (int y = 0; y < img.spec().height; ++y)
        for (int x = 0; x < img.spec().width; ++x)
            m = std::max(m, Yr(img, x, y));
    return m;
}

// Compares tonemap() output with rgb * expected_scale(Yr) for every pixel.
void expect_scale(const OIIO::ImageBuf& src, const ToneParams& p,
                  const std::function<double(double)>& expected)
{
    OIIO::ImageBuf out = run(src, p);
    for (int y = 0; y < src.spec().height; ++y)
        for (int x = 0; x < src.spec().width; ++x) {
            double k = expected(Yr(src, x, y));
            for (int c = 0; c < 3; ++c) {
                double want = px(src, x, y, c) * k;
                ASSERT_NEAR(px(out, x, y, c), want, 1e-5 * std::abs(want) + 1e-30)
                    << tone_op_name(p.op) << " at " << x << "," << y;
            }
        }
}

}  // namespace

TEST(ToneFormulas, Linear)
{
    ToneParams p;
    p.op = ToneOp::Linear;
    p.linear.exposure = 1.5;
    expect_scale(scene(), p, [](double) { return std::pow(2.0, 1.5); });
}

TEST(ToneFormulas, MaxWhite)
{
    OIIO::ImageBuf img = scene();
    const double m = max_Yr(img);
    ToneParams p;
    p.op = ToneOp::MaxWhite;
    expect_scale(img, p, [&](double) { return 1.0 / m; });
}

TEST(ToneFormulas, ContrastWard94)
{
    OIIO::ImageBuf img = scene();
    ToneParams p;
    p.op = ToneOp::Contrast;
    const double Ywa = log_average(img, 683), Yda = 50;
    const double s = std::pow((1.219 + std::pow(Yda, 0.4)) / (1.219 + std::pow(Ywa, 0.4)), 2.5);
    expect_scale(img, p, [&](double) { return s * 683 / 100; });
}

TEST(ToneFormulas, NonlinearPbrt)
{
    OIIO::ImageBuf img = scene();
    ToneParams p;
    p.op = ToneOp::Nonlinear;
    const double Yw = log_average(img, 683) / 683;
    expect_scale(img, p, [&](double Y) { return (1 + Y / (Yw * Yw)) / (1 + Y); });
    p.nonlinear.white = 3.0;
    expect_scale(img, p, [&](double Y) { return (1 + Y / 9.0) / (1 + Y); });
}

TEST(ToneFormulas, Reinhard02Global)
{
    OIIO::ImageBuf img = scene();
    ToneParams p;
    p.op = ToneOp::Reinhard02;
    const double Lbar = log_average(img, 683) / 683;
    const double a = 0.18, Lwhite = a / Lbar * max_Yr(img);
    expect_scale(img, p, [&](double Y) {
        double L = a / Lbar * Y;
        double Ld = L * (1 + L / (Lwhite * Lwhite)) / (1 + L);
        return Y > 0 ? Ld / Y : a / Lbar;
    });
    // The brightest pixel maps to display white.
    OIIO::ImageBuf out = run(img, p);
    EXPECT_NEAR(max_Yr(out), 1.0, 1e-5);
}

TEST(ToneFormulas, Drago03)
{
    OIIO::ImageBuf img = scene();
    ToneParams p;
    p.op = ToneOp::Drago03;
    const double avg = log_average(img, 683) / 683, Lmax = max_Yr(img) / avg;
    const double bp = std::log(0.85) / std::log(0.5);
    expect_scale(img, p, [&](double Y) {
        double Lw = Y / avg;
        double Ld = std::log(Lw + 1) / std::log(2 + 8 * std::pow(Lw / Lmax, bp)) / std::log10(Lmax + 1);
        return Ld / Y;
    });
}

TEST(ToneInvariants, GlobalOperatorsAreMonotonic)
{
    // A grey ramp over eight decades, in increasing order.
    OIIO::ImageBuf ramp = make_image(400, 1, 3, [](int x, int, int) {
        return float(std::pow(10.0, -4 + 8.0 * x / 399));
    });
    for (ToneOp op : kAllOps) {
        if (!tone_op_is_global(op))
            continue;
        ToneParams p;
        p.op = op;
        OIIO::ImageBuf out = run(ramp, p);
        for (int x = 1; x < 400; ++x)
            ASSERT_GE(px(out, x, 0, 1), px(out, x - 1, 0, 1) * (1 - 1e-6)) << tone_op_name(op) << " at " << x;
        EXPECT_GT(px(out, 399, 0, 1), px(out, 0, 0, 1)) << tone_op_name(op);
    }
}

TEST(ToneInvariants, HueIsKept)
{
    OIIO::ImageBuf img = scene();
    for (ToneOp op : kAllOps) {
        ToneParams p;
        p.op = op;
        OIIO::ImageBuf out = run(img, p);
        for (int y = 0; y < 32; y += 5)
            for (int x = 0; x < 48; x += 7) {
                double k = px(out, x, y, 1) / px(img, x, y, 1);
                ASSERT_NEAR(px(out, x, y, 0), px(img, x, y, 0) * k, 1e-4 * px(out, x, y, 0) + 1e-30);
                ASSERT_NEAR(px(out, x, y, 2), px(img, x, y, 2) * k, 1e-4 * px(out, x, y, 2) + 1e-30);
            }
    }
}

TEST(ToneHardCases, EveryOperatorStaysFinite)
{
    struct Case { const char* name; OIIO::ImageBuf img; };
    std::vector<Case> cases;
    cases.push_back({"zero", make_image(16, 8, 3, [](int, int, int) { return 0.0f; })});
    cases.push_back({"constant", make_image(16, 8, 3, [](int, int, int) { return 0.5f; })});
    cases.push_back({"1x1", make_image(1, 1, 3, [](int, int, int c) { return 0.25f + c; })});
    cases.push_back({"1xN", make_image(1, 37, 3, [](int, int y, int) { return 0.01f * (y + 1); })});
    cases.push_back({"Nx1", make_image(37, 1, 3, [](int x, int, int) { return 0.01f * (x + 1); })});
    cases.push_back({"negatives", make_image(16, 8, 3, [](int x, int y, int c) {
                         return (x + y + c) % 3 == 0 ? -0.3f : 0.4f * hash01(x, y, c);
                     })});
    cases.push_back({"sun 1e6", make_image(32, 16, 3, [](int x, int y, int) {
                         return x == 20 && y == 5 ? 1e6f * 512 : 0.1f + 0.9f * hash01(x, y, 0);
                     })});
    cases.push_back({"near FLT_MAX", make_image(8, 4, 3, [](int x, int, int) {
                         return x == 3 ? FLT_MAX : 1.0f;
                     })});
    cases.push_back({"denormals", make_image(8, 4, 3, [](int x, int, int) {
                         return x % 2 ? 1e-42f : 1e-39f;
                     })});
    for (const Case& c : cases)
        for (ToneOp op : kAllOps)
            for (Accuracy acc : {Accuracy::Fast, Accuracy::Exact}) {
                ToneParams p;
                p.op = op;
                p.common.accuracy = acc;
                OIIO::ImageBuf out = run(c.img, p);
                for (int y = 0; y < out.spec().height; ++y)
                    for (int x = 0; x < out.spec().width; ++x)
                        for (int ch = 0; ch < 3; ++ch)
                            ASSERT_TRUE(std::isfinite(px(out, x, y, ch)))
                                << c.name << " " << tone_op_name(op) << " " << x << "," << y;
            }
}

TEST(ToneHardCases, AllBlackStaysBlack)
{
    OIIO::ImageBuf zero = make_image(9, 5, 3, [](int, int, int) { return 0.0f; });
    for (ToneOp op : kAllOps) {
        ToneParams p;
        p.op = op;
        OIIO::ImageBuf out = run(zero, p);
        EXPECT_EQ(px(out, 4, 2, 1), 0.0f) << tone_op_name(op);
    }
}

// Out-of-gamut pixels whose luminance is <= 0 (a resize's ringing): each
// is given the magnitude of the grey around it, in colour with a negative
// channel (0.5, -0.2, 0) and all negative (the undershoot next to a sun).
// out = rgb Ld(Y) / Y at Y -> 0 gave ward97 5e27 and durand02 7e5 for display
// values around 0.04, and an all-negative pixel in a bright patch the
// operators' slope at black (reinhard02: -200 a / Lbar).  Now (the rule,
// docs/tonemap.md) no channel exceeds the operator's brightest in-gamut
// value times the pixel's ratio max |c| / |Y| (1 for ward97 and durand02,
// whose bound is the largest channel), nor 1.5 times its neighbours where
// that ratio is near 1 (all negative) or the bound the largest channel.
TEST(ToneHardCases, PixelsWithoutLuminanceStayBounded)
{
    const int W = 64, H = 32;
    // Grey over five decades left to right, a bright patch and a sun.
    auto grey = [](int x, int y) {
        if (x >= 40 && x < 48 && y >= 20 && y < 28)
            return 200.0f;
        return float(0.001 * std::pow(10.0, 4.0 * x / (W - 1)));
    };
    struct Spot { int x, y; float r, g, b; };  // colour as multiples of the grey there
    const Spot spots[] = {{10, 10, 1, -0.4f, 0}, {30, 12, 1, -0.4f, 0}, {55, 8, 1, -0.4f, 0},
                          {3, 25, 1.2f, -0.5f, 0.1f}, {44, 24, -1, -0.93f, -0.65f},
                          {50, 20, -1, -0.93f, -0.65f}, {20, 28, 0, -0.2f, 0}};
    OIIO::ImageBuf img = make_image(W, H, 3, [&](int x, int y, int c) {
        if (x == 60 && y == 3)
            return 5000.0f;
        for (const Spot& s : spots)
            if (s.x == x && s.y == y)
                return grey(x, y) * (c == 0 ? s.r : c == 1 ? s.g : s.b);
        return grey(x, y);
    });
    for (const Spot& s : spots)
        ASSERT_LE(0.212671 * px(img, s.x, s.y, 0) + 0.715160 * px(img, s.x, s.y, 1)
                      + 0.072169 * px(img, s.x, s.y, 2), 0.0);
    auto peak = [](const OIIO::ImageBuf& o, int x, int y) {
        return std::max({std::abs(px(o, x, y, 0)), std::abs(px(o, x, y, 1)), std::abs(px(o, x, y, 2))});
    };
    for (ToneOp op : kAllOps)
        for (Accuracy acc : {Accuracy::Fast, Accuracy::Exact})
            for (double sat : {1.0, 0.7}) {
                ToneParams p;
                p.op = op;
                p.common.accuracy = acc;
                p.common.saturation = sat;
                OIIO::ImageBuf out = run(img, p);
                double brightest = 0;  // the operator's largest display value here
                for (int y = 0; y < H; ++y)
                    for (int x = 0; x < W; ++x)
                        if (Yr(img, x, y) > 0)
                            brightest = std::max(brightest, double(peak(out, x, y)));
                for (const Spot& s : spots) {
                    double around = 0;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx)
                            if (dx || dy)
                                around = std::max(around, double(peak(out, s.x + dx, s.y + dy)));
                    const double v = peak(out, s.x, s.y);
                    const double Y = -(0.212671 * s.r + 0.715160 * s.g + 0.072169 * s.b);
                    const double ratio = std::max({std::abs(s.r), std::abs(s.g), std::abs(s.b)}) / Y;
                    const bool channels = op == ToneOp::Ward97 || op == ToneOp::Durand02;
                    EXPECT_LE(v, (channels ? 1.0 : ratio) * brightest)
                        << tone_op_name(op) << " at " << s.x << "," << s.y;
                    if (channels || s.r < 0) {
                        EXPECT_LE(v, 1.5 * around) << tone_op_name(op) << " at " << s.x << ","
                                                   << s.y << " (neighbours up to " << around << ")";
                    }
                }
            }
}

// The same rule leaves in-gamut pixels alone: an image without a pixel of
// Yr <= 0 maps as it did (every operator's scale of the in-gamut pixels
// is independent of the out-of-gamut ones, which differ only in colour).
TEST(ToneHardCases, OnlyPixelsWithoutLuminanceChange)
{
    OIIO::ImageBuf base = scene(40, 24), oog = base.copy(OIIO::TypeFloat);
    // Same luminance 0 in both: black in one, colour with Y = 0 in the other.
    const int xs[] = {5, 17, 30}, ys[] = {4, 11, 20};
    for (int k = 0; k < 3; ++k) {
        const float r = 0.8f * float(k + 1);
        const float g = -0.3f * r;  // Yr = (0.2127 - 0.2145) r < 0
        for (int c = 0; c < 3; ++c)
            px(base, xs[k], ys[k], c) = 0;
        px(oog, xs[k], ys[k], 0) = r, px(oog, xs[k], ys[k], 1) = g, px(oog, xs[k], ys[k], 2) = 0;
    }
    for (ToneOp op : kAllOps) {
        ToneParams p;
        p.op = op;
        OIIO::ImageBuf a = run(base, p), b = run(oog, p);
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 40; ++x) {
                if (Yr(oog, x, y) <= 0)
                    continue;
                for (int c = 0; c < 3; ++c)
                    ASSERT_EQ(px(a, x, y, c), px(b, x, y, c)) << tone_op_name(op) << " at " << x << "," << y;
            }
    }
}

// The rule's value: for a global operator whose scale s is finite at 0, a
// pixel with Yr <= 0 gets rgb min(s(0), s(|Y|)), as its mirror image -rgb
// (reinhard02's s from its formula, evaluated here independently).
TEST(ToneFormulas, Reinhard02PixelWithoutLuminance)
{
    OIIO::ImageBuf img = scene();
    for (int c = 0; c < 3; ++c)
        px(img, 7, 9, c) = -30.0f * float(c + 1);  // Yr < 0, m = 90
    ToneParams p;
    p.op = ToneOp::Reinhard02;
    OIIO::ImageBuf out = run(img, p);
    const double K = p.common.scene_nits;
    const double k = 0.18 / (log_average(img, K) / K);
    const double Lw = k * max_Yr(img);
    auto s = [&](double Y) { return k * (1 + k * Y / (Lw * Lw)) / (1 + k * Y); };
    const double Yneg = 30.0 * (0.212671 + 2 * 0.715160 + 3 * 0.072169);
    const double want = std::min(s(0), s(Yneg));
    EXPECT_LT(want, 0.5 * s(0));  // the limit is what binds here
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(px(out, 7, 9, c), -30.0 * (c + 1) * want, 2e-5 * 30 * (c + 1) * want) << c;
}

TEST(ToneHardCases, XYZGivesTheSameScaleAsRec709)
{
    OIIO::ImageBuf rgb = scene(40, 24);
    OIIO::ImageBuf xyz = rgb.copy(OIIO::TypeFloat);
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 40; ++x) {
            float r = px(rgb, x, y, 0), g = px(rgb, x, y, 1), b = px(rgb, x, y, 2);
            px(xyz, x, y, 0) = 0.412453f * r + 0.357580f * g + 0.180423f * b;
            px(xyz, x, y, 1) = 0.212671f * r + 0.715160f * g + 0.072169f * b;
            px(xyz, x, y, 2) = 0.019334f * r + 0.119193f * g + 0.950227f * b;
        }
    float wrgb[3], wxyz[3];
    std::string err;
    ASSERT_TRUE(test_config().luminance_weights("lin_rec709", wrgb, err)) << err;
    ASSERT_TRUE(test_config().luminance_weights("CIE-XYZ-D65", wxyz, err)) << err;
    for (ToneOp op : kAllOps) {
        ToneParams p;
        p.op = op;
        Luminance La = luminance(rgb, wrgb), Lb = luminance(xyz, wxyz);
        auto sa = tone_scale(La, compute_stats(La, 683), p);
        auto sb = tone_scale(Lb, compute_stats(Lb, 683), p);
        for (size_t i = 0; i < sa.size(); ++i)
            ASSERT_NEAR(sa[i], sb[i], 1e-4 * sa[i] + 1e-30) << tone_op_name(op) << " " << i;
    }
}

// The fast filters against the exact ones, on a scene with sharp edges
// (the hard case for recursive filters); tolerances from bench_tonemap.
TEST(ToneLocal, FastIsCloseToExact)
{
    OIIO::ImageBuf img = make_image(96, 64, 3, [](int x, int y, int c) {
        bool bright = (x / 16 + y / 16) % 2 == 0;
        return (bright ? 20.0f : 0.05f) * (0.5f + hash01(x, y, c));
    });
    const struct { ToneOp op; double tol; } ops[] = {
        {ToneOp::HighContrast, 0.05}, {ToneOp::Reinhard02Local, 0.03}, {ToneOp::Durand02, 0.05}};
    for (const auto& o : ops) {
        ToneParams p;
        p.op = o.op;
        Luminance L = luminance(img, kW709);
        ToneStats s = compute_stats(L, 683);
        p.common.accuracy = Accuracy::Exact;
        auto exact = tone_scale(L, s, p);
        p.common.accuracy = Accuracy::Fast;
        auto fast = tone_scale(L, s, p);
        double sum = 0;
        for (size_t i = 0; i < exact.size(); ++i)
            sum += std::abs(fast[i] - exact[i]) / exact[i];
        EXPECT_LT(sum / exact.size(), o.tol) << tone_op_name(o.op);
    }
}

TEST(ToneLocal, GaussianBlurMatchesItsDefinition)
{
    const int w = 41, h = 23;
    std::vector<float> src(w * h), out(w * h);
    for (int i = 0; i < w * h; ++i)
        src[i] = float(i % 7 == 0 ? 100.0 : 1.0 + hash01(i, 3, 1));
    for (double sigma : {0.7, 2.0, 5.0}) {
        gaussian_blur(src.data(), out.data(), w, h, sigma, Accuracy::Exact);
        // Independent: direct 2-D sum with clamp-to-edge, normalised.
        for (int y = 0; y < h; y += 4)
            for (int x = 0; x < w; x += 5) {
                double num = 0, den = 0;
                const int r = int(std::ceil(4 * sigma));
                for (int dy = -r; dy <= r; ++dy)
                    for (int dx = -r; dx <= r; ++dx) {
                        int xx = std::clamp(x + dx, 0, w - 1), yy = std::clamp(y + dy, 0, h - 1);
                        double wt = std::exp(-0.5 * (dx * dx + dy * dy) / (sigma * sigma));
                        num += wt * src[yy * w + xx], den += wt;
                    }
                ASSERT_NEAR(out[y * w + x], num / den, 1e-5 * num / den);
            }
        // Fast keeps a constant constant (mass is conserved).
        std::vector<float> flat(w * h, 3.0f), fo(w * h);
        gaussian_blur(flat.data(), fo.data(), w, h, sigma, Accuracy::Fast);
        for (float v : fo)
            ASSERT_NEAR(v, 3.0f, 1e-4);
    }
}

TEST(ToneStatsTest, PercentileAndMerge)
{
    Luminance L;
    L.width = 1000, L.height = 1;
    for (int i = 0; i < 1000; ++i)
        L.Yr.push_back(float(std::pow(10.0, -2 + 4.0 * hash01(i, 1, 2))));
    ToneStats s = compute_stats(L, 683);
    std::vector<float> sorted = L.Yr;
    std::sort(sorted.begin(), sorted.end());
    for (double pc : {10.0, 50.0, 90.0, 99.0}) {
        double exact = 683.0 * sorted[size_t(pc / 100 * 1000) - 1];
        EXPECT_NEAR(s.percentile(pc), exact, 0.015 * exact) << pc;
    }
    EXPECT_NEAR(s.percentile(100), 683.0 * sorted.back(), 1e-3);

    // Without the histogram the pass gives the same sums, bit for bit, and no
    // percentiles (what the operators that read none are given).
    L.Yr[7] = 0;  // a black pixel, which only the histogram counts
    s = compute_stats(L, 683);
    ToneStats bare = compute_stats(L, 683, 0, false);
    EXPECT_TRUE(bare.hist.empty());
    EXPECT_EQ(bare.zeros, 0);
    EXPECT_EQ(s.zeros, 1);
    EXPECT_EQ(bare.count, s.count);
    EXPECT_EQ(bare.log_sum, s.log_sum);
    EXPECT_EQ(bare.ymin, s.ymin);
    EXPECT_EQ(bare.ymax, s.ymax);
    EXPECT_EQ(bare.percentile(50), 0);

    // Merging two halves equals the statistics of the whole.
    Luminance a = L, b = L;
    a.Yr.resize(400), a.width = 400;
    b.Yr.erase(b.Yr.begin(), b.Yr.begin() + 400), b.width = 600;
    ToneStats m = compute_stats(a, 683);
    m.merge(compute_stats(b, 683));
    EXPECT_EQ(m.count, s.count);
    EXPECT_NEAR(m.log_average(), s.log_average(), 1e-9 * s.log_average());
    EXPECT_EQ(m.ymax, s.ymax);
    EXPECT_EQ(m.ymin, s.ymin);
    EXPECT_EQ(m.hist, s.hist);

    // JSON round trip is exact.
    add_fovea_stats(s, L, 683, 40);
    ToneStats back;
    std::string err;
    ASSERT_TRUE(back.from_json(s.to_json(), err)) << err;
    EXPECT_EQ(back.count, s.count);
    EXPECT_EQ(back.log_sum, s.log_sum);
    EXPECT_EQ(back.ymax, s.ymax);
    EXPECT_EQ(back.hist, s.hist);
    EXPECT_EQ(back.fovea_hist, s.fovea_hist);
    EXPECT_FALSE(back.from_json("{\"count\": 3}", err));
    EXPECT_FALSE(back.from_json("not json", err));
}

// A statistics file written by the hand-written writer of hdrfilm 0.1
// (`hdrtonemap data/courtyard.exr --stats-out`, before nlohmann-json) still
// reads, to the figures it holds, and reads back the same after a rewrite.
TEST(ToneStatsJson, OldFilesStillRead)
{
    std::ifstream in(std::string(HDRFILM_SOURCE_DIR) + "/tests/data/tonestats-v1.json");
    ASSERT_TRUE(in);
    std::stringstream text;
    text << in.rdbuf();
    ToneStats s;
    std::string err;
    ASSERT_TRUE(s.from_json(text.str(), err)) << err;
    EXPECT_EQ(s.count, 1024 * 512);  // data/courtyard.exr's pixels
    EXPECT_EQ(s.zeros, 369);
    EXPECT_EQ(s.log_sum, 2064050.1092478372);
    EXPECT_EQ(s.ymin, 3.7296340646975068e-05);
    EXPECT_EQ(s.ymax, 36118.914039611816);
    EXPECT_EQ(s.fovea_count, 800);
    ASSERT_EQ(int(s.hist.size()), ToneStats::kBins);
    ASSERT_EQ(int(s.fovea_hist.size()), ToneStats::kBins);
    // Self-consistent: the bins and the zeros count every pixel, and the
    // figures the old writer printed for people follow from what was read.
    double sum = 0;
    for (double h : s.hist)
        sum += h;
    EXPECT_EQ(int64_t(sum) + s.zeros, s.count);
    EXPECT_NEAR(s.log_average(), 51.257561773284436, 1e-12);
    EXPECT_NEAR(s.percentile(50), 34.4367055, 1e-6);
    EXPECT_NEAR(s.percentile(99.9), 12674.639, 1e-3);
    // Written again (now through nlohmann-json) and read: the same.
    ToneStats back;
    ASSERT_TRUE(back.from_json(s.to_json(), err)) << err;
    EXPECT_EQ(back.count, s.count);
    EXPECT_EQ(back.log_sum, s.log_sum);
    EXPECT_EQ(back.ymin, s.ymin);
    EXPECT_EQ(back.ymax, s.ymax);
    EXPECT_EQ(back.zeros, s.zeros);
    EXPECT_EQ(back.hist, s.hist);
    EXPECT_EQ(back.fovea_hist, s.fovea_hist);
    EXPECT_EQ(back.fovea_count, s.fovea_count);
    EXPECT_EQ(back.fovea_min, s.fovea_min);
    EXPECT_EQ(back.fovea_max, s.fovea_max);
}

// A double as the statistics file spells it (the shortest that reads back).
std::string Json_number(double v)
{
    ToneStats s;
    s.log_sum = v;
    const std::string t = s.to_json();
    const size_t at = t.find("\"log_sum\": ") + 11;
    return t.substr(at, t.find(',', at) - at);
}

// The reader refuses what it cannot use, with a one-line reason.
TEST(ToneStatsJson, MalformedFilesAreRefused)
{
    std::string good = [] {
        ToneStats s;
        // Consistent: two pixels of Y = 1.005 (bin 2000 is [1, 1.0116)).
        s.count = 2, s.log_sum = 2 * std::log(1.005 + 1e-4), s.ymin = 1.005, s.ymax = 1.005;
        s.hist.assign(ToneStats::kBins, 0);
        s.hist[2000] = 2;
        return s.to_json();
    }();
    ToneStats s;
    std::string err;
    ASSERT_TRUE(s.from_json(good, err)) << err;
    auto refused = [&](const std::string& text, const std::string& why) {
        ToneStats t;
        std::string e;
        EXPECT_FALSE(t.from_json(text, e)) << why << ": " << text.substr(0, 80);
        EXPECT_NE(e.find(why), std::string::npos) << e;
        EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    };
    auto with = [&](const std::string& from, const std::string& to) {
        std::string t = good;
        size_t at = t.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return t.replace(at, from.size(), to);
    };
    refused("not json", "not JSON");
    refused("", "not JSON");
    refused(good.substr(0, good.size() / 2), "not JSON");
    refused("[1, 2]", "expected a JSON object");
    refused("{\"count\": 3}", "incomplete statistics");
    // min and max are required: the operators use them (a file without
    // "max" was read with max 0, and its rewrite refused).
    refused(with("\"min\": 1.005,", ""), "incomplete statistics");
    refused(with("\"max\": 1.005,", ""), "incomplete statistics");
    refused(with("\"hdrfilm-tonestats 1\"", "\"other 1\""), "not an hdrfilm statistics file");
    refused(with("[-10,10,4000]", "[-10,10,400]"), "histogram layout");
    refused(with("\"count\": 2", "\"count\": -2"), "'count'");
    refused(with("\"count\": 2", "\"count\": 2.5"), "'count'");
    refused(with("\"count\": 2", "\"count\": 1e300"), "'count'");
    refused(with("\"count\": 2", "\"count\": \"2\""), "'count'");
    const std::string log_sum = "\"log_sum\": " + Json_number(2 * std::log(1.005 + 1e-4));
    refused(with(log_sum, "\"log_sum\": null"), "'log_sum'");
    refused(with("\"zeros\": 0", "\"zeros\": 99999999999999999999"), "'zeros'");
    refused(with("[0,0,", "[-1,0,"), "'hist'");
    refused(with("[0,0,", "[0,"), "'hist'");
    // Members that contradict each other (hand-edited files).
    refused(with("\"count\": 2", "\"count\": 5"), "hold 2 pixels, 'count' says 5");
    refused(with("\"count\": 2", "\"count\": 1"), "'count' says 1");
    refused(with("\"zeros\": 0", "\"zeros\": 3"), "hold 5 pixels, 'count' says 2");
    refused(with("\"zeros\": 0", "\"zeros\": 1"), "hold 3 pixels");
    refused(with(log_sum, "\"log_sum\": 1e300"), "not a mean of ln");
    refused(with(log_sum, "\"log_sum\": -1e300"), "not a mean of ln");
    refused(with(log_sum, "\"log_sum\": -19"), "not a mean of ln");  // mean -9.5 < ln 1e-4
    refused(with(log_sum, "\"log_sum\": 1.5"), "not a mean of ln");   // mean 0.75 > ln 1.005
    refused(with("\"min\": 1.005", "\"min\": 1e9"), "'min' (1000000000) exceeds 'max'");
    refused(with("\"max\": 1.005", "\"max\": 1e9"), "'max' (1000000000) is not in the histogram's highest");
    refused(with("\"max\": 1.005", "\"max\": 1.004"), "'min' (1.0049999999999999) exceeds");
    refused(with("\"min\": 1.005", "\"min\": 1.5"), "exceeds 'max'");
    refused(with("\"max\": 1.005", "\"max\": -1"), "negative 'min' or 'max'");
    refused(with("\"min\": 1.005", "\"min\": 0.5"), "'min' (0.5) is not in the histogram's lowest");
    refused(with("\"min\": 1.005", "\"min\": 0"), "'min' (0) is not in");
}

// Every file the tool writes reads back: a frame's (through luminance and
// compute_stats, as --stats-out), a shot's merged from frames of different
// exposure and size, with black and out-of-gamut pixels, and the
// adaptation's (bins that are shares of a mass, not whole counts).
TEST(ToneStatsJson, WhatTheToolWritesReadsBack)
{
    std::vector<ToneStats> frames;
    for (int i = 0; i < 5; ++i) {
        OIIO::ImageBuf img = make_image(40 + 3 * i, 24, 3, [&](int x, int y, int c) {
            if ((x + y) % 11 == 0)
                return 0.0f;
            if ((x + 2 * y) % 13 == 0)
                return c == 1 ? -0.5f : 0.2f;
            return float(std::pow(10.0, -4 + 8 * hash01(x, y, 5)) * (0.5 + hash01(x, y, c)) * (i + 1));
        });
        ToneParams p;
        frames.push_back(frame_stats(img, kW709, p, true));
    }
    ToneStats merged;
    for (const ToneStats& f : frames)
        merged.merge(f);
    ToneAdaptation adapt(3);
    std::vector<ToneStats> all = frames;
    all.push_back(merged);
    for (const ToneStats& f : frames)
        all.push_back(adapt.next(f));
    for (size_t k = 0; k < all.size(); ++k) {
        ToneStats back;
        std::string err;
        EXPECT_TRUE(back.from_json(all[k].to_json(), err)) << k << ": " << err;
    }
}

TEST(ToneFormulas, CapacityAndThresholdFunctions)
{
    EXPECT_NEAR(pbrt_capacity(0.0014), 1.0, 1e-12);
    EXPECT_NEAR(pbrt_capacity(0.0034), 2.4483, 1e-12);
    EXPECT_NEAR(pbrt_capacity(1.0), 16.563, 1e-12);
    EXPECT_NEAR(pbrt_capacity(7.2444), 32.0693, 1e-12);
    // Increasing everywhere (T is monotonic).
    for (double y = 1e-5; y < 1e5; y *= 1.1)
        EXPECT_GT(pbrt_capacity(y * 1.1), pbrt_capacity(y));
    EXPECT_NEAR(ward97_log_tvi(1e-5), -2.86, 1e-12);
    EXPECT_NEAR(ward97_log_tvi(1000), 3 - 1.255, 1e-12);
}

TEST(ToneFormulas, MaxWhitePercentile)
{
    // Yr = 1..100 in 100 pixels: the 50th percentile is 50.
    OIIO::ImageBuf img = make_image(100, 1, 3, [](int x, int, int) { return float(x + 1); });
    ToneParams p;
    p.op = ToneOp::MaxWhite;
    p.maxwhite.percentile = 50;
    OIIO::ImageBuf out = run(img, p);
    EXPECT_NEAR(px(out, 49, 0, 1), 1.0, 0.015);  // histogram resolution
    EXPECT_GT(px(out, 99, 0, 1), 1.9f);          // brighter pixels go past white
}

TEST(ToneFormulas, Saturation)
{
    OIIO::ImageBuf img = scene();
    ToneParams p;
    p.op = ToneOp::Reinhard02;
    OIIO::ImageBuf base = run(img, p);
    p.common.saturation = 0.5;
    OIIO::ImageBuf out = run(img, p);
    for (int y = 0; y < 32; y += 3)
        for (int x = 0; x < 48; x += 5) {
            const double Yin = Yr(img, x, y), Yout = Yr(base, x, y);
            for (int c = 0; c < 3; ++c) {
                double want = std::pow(px(img, x, y, c) / Yin, 0.5) * Yout;
                ASSERT_NEAR(px(out, x, y, c), want, 1e-5 * want);
            }
        }
}

TEST(ToneHardCases, NaNAndInfAfterThePolicyAndWard97Human)
{
    OIIO::ImageBuf img = scene(20, 12);
    px(img, 3, 4, 0) = std::numeric_limits<float>::quiet_NaN();
    px(img, 10, 5, 2) = std::numeric_limits<float>::infinity();
    ASSERT_EQ(repair_nonfinite(img, Nonfinite::Fix), 2);
    for (ToneOp op : kAllOps)
        for (bool human : {false, true}) {
            ToneParams p;
            p.op = op;
            p.ward97.human = human;
            OIIO::ImageBuf out = run(img, p);
            for (int y = 0; y < 12; ++y)
                for (int x = 0; x < 20; ++x)
                    for (int c = 0; c < 3; ++c)
                        ASSERT_TRUE(std::isfinite(px(out, x, y, c))) << tone_op_name(op);
        }
    // --human changes ward97's curve on a high-range scene.
    OIIO::ImageBuf hdr = scene(64, 32);
    ToneParams a, b;
    a.op = b.op = ToneOp::Ward97;
    b.ward97.human = true;
    OIIO::ImageBuf ra = run(hdr, a), rb = run(hdr, b);
    double diff = 0;
    for (int x = 0; x < 64; ++x)
        diff += std::abs(px(ra, x, 7, 1) - px(rb, x, 7, 1));
    EXPECT_GT(diff, 1e-3);
}

TEST(ToneIBA, EachOperatorsFunctionMatchesTheParamsPath)
{
    OIIO::ImageBuf img = scene(40, 24);
    ToneCommon c;
    using Fn = std::function<bool(OIIO::ImageBuf&, const OIIO::ImageBuf&)>;
    const struct { ToneOp op; Fn fn; } ops[] = {
        {ToneOp::Linear, [&](auto& d, auto& s) { return tonemap_linear(d, s, LinearParams{1.0}, c, kW709); }},
        {ToneOp::MaxWhite, [&](auto& d, auto& s) { return tonemap_maxwhite(d, s, {}, c, kW709); }},
        {ToneOp::Contrast, [&](auto& d, auto& s) { return tonemap_contrast(d, s, {}, c, kW709); }},
        {ToneOp::HighContrast, [&](auto& d, auto& s) { return tonemap_highcontrast(d, s, {}, c, kW709); }},
        {ToneOp::Nonlinear, [&](auto& d, auto& s) { return tonemap_nonlinear(d, s, {}, c, kW709); }},
        {ToneOp::Reinhard02, [&](auto& d, auto& s) { return tonemap_reinhard02(d, s, {}, c, kW709); }},
        {ToneOp::Reinhard02Local, [&](auto& d, auto& s) { return tonemap_reinhard02_local(d, s, {}, c, kW709); }},
        {ToneOp::Drago03, [&](auto& d, auto& s) { return tonemap_drago03(d, s, {}, c, kW709); }},
        {ToneOp::Durand02, [&](auto& d, auto& s) { return tonemap_durand02(d, s, {}, c, kW709); }},
        {ToneOp::Ward97, [&](auto& d, auto& s) { return tonemap_ward97(d, s, {}, c, kW709); }},
    };
    for (const auto& o : ops) {
        ToneParams p;
        p.op = o.op;
        p.linear.exposure = 1.0;
        OIIO::ImageBuf want = run(img, p), got;
        ASSERT_TRUE(o.fn(got, img)) << tone_op_name(o.op);
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 40; ++x)
                for (int ch = 0; ch < 3; ++ch)
                    ASSERT_EQ(px(got, x, y, ch), px(want, x, y, ch)) << tone_op_name(o.op);
    }
}

TEST(ToneIBA, RegionOfInterest)
{
    OIIO::ImageBuf img = scene(40, 24);
    const OIIO::ROI roi(10, 30, 4, 20, 0, 1, 0, 3);
    ToneParams p;
    p.op = ToneOp::Reinhard02;
    OIIO::ImageBuf out;
    ASSERT_TRUE(tonemap(out, img, p, kW709, nullptr, roi));
    // Inside: the region tone mapped on its own statistics; outside: as it was.
    OIIO::ImageBuf alone = run(OIIO::ImageBufAlgo::cut(img, roi), p);
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 40; ++x)
            for (int c = 0; c < 3; ++c) {
                const bool in = roi.contains(x, y);
                ASSERT_EQ(px(out, x, y, c), in ? px(alone, x - 10, y - 4, c) : px(img, x, y, c))
                    << x << "," << y;
            }
    // In place works too (dst is src).
    OIIO::ImageBuf same = img.copy(OIIO::TypeFloat);
    ASSERT_TRUE(tonemap(same, same, p, kW709));
    EXPECT_EQ(px(same, 5, 5, 1), px(run(img, p), 5, 5, 1));
}

TEST(ToneIBA, RefusesWhatItCannotMap)
{
    OIIO::ImageBuf half(OIIO::ImageSpec(4, 4, 3, OIIO::TypeHalf));
    OIIO::ImageBuf out;
    EXPECT_FALSE(tonemap(out, half, ToneParams{}, kW709));
    EXPECT_TRUE(out.has_error());
}

// A luminance image (channels.h): its Y is Yr, mapped by the operator's
// scale, so it comes out as the grey R = G = B = Y of the same luminance
// does (the weights add up to 1 to float precision); data after it untouched.
TEST(ToneIBA, LuminanceImageMapsAsItsGrey)
{
    auto v = [](int x, int y) { return 0.01f * float((x * 7 + y * 13) % 50) + 0.001f * x; };
    OIIO::ImageBuf y = make_image(16, 8, 2, [&](int x, int yy, int c) { return c ? 3.0f : v(x, yy); });
    y.specmod().channelnames = {"Y", "Z"};
    OIIO::ImageBuf grey = make_image(16, 8, 3, [&](int x, int yy, int) { return v(x, yy); });
    for (ToneOp op : {ToneOp::Reinhard02, ToneOp::MaxWhite, ToneOp::Drago03, ToneOp::Durand02}) {
        ToneParams p;
        p.op = op;
        OIIO::ImageBuf a = run(y, p), b = run(grey, p);
        ASSERT_EQ(a.nchannels(), 2);
        for (int j = 0; j < 8; ++j)
            for (int i = 0; i < 16; ++i) {
                EXPECT_NEAR(px(a, i, j, 0), px(b, i, j, 1), 2e-5 * (1 + px(b, i, j, 1)))
                    << tone_op_name(op) << " at " << i << "," << j;
                EXPECT_EQ(px(a, i, j, 1), 3.0f);
            }
    }
    Luminance L = luminance(y, kW709);
    EXPECT_EQ(L.at(5, 3), v(5, 3));  // Yr is Y itself
}

// ---- temporal adaptation (--adapt-frames) ------------------------------

namespace {

// The statistics of a frame of two grey levels, a and 4a, in equal parts.
ToneStats two_levels(double a, int w = 64, int h = 32)
{
    OIIO::ImageBuf img = make_image(w, h, 3, [a](int x, int, int) { return float(x % 2 ? 4 * a : a); });
    Luminance L = luminance(img, kW709);
    return compute_stats(L, 683);
}

}  // namespace

TEST(ToneAdaptation, AConstantShotKeepsItsStatistics)
{
    const ToneStats own = two_levels(0.05);
    ToneAdaptation adapt(5);
    for (int i = 0; i < 6; ++i) {
        ToneStats s = adapt.next(own);
        EXPECT_NEAR(s.log_average(), own.log_average(), 1e-9 * own.log_average());
        EXPECT_NEAR(s.ymax, own.ymax, 1e-9 * own.ymax);
        EXPECT_NEAR(s.ymin, own.ymin, 1e-9 * own.ymin);
        EXPECT_EQ(s.count, own.count);
        for (double p : {10.0, 50.0, 90.0})
            EXPECT_NEAR(s.percentile(p), own.percentile(p), 0.012 * own.percentile(p)) << p;
    }
}

TEST(ToneAdaptation, AStepIsFollowedExponentiallyInTheLogDomain)
{
    // Frames 1-3 at level a, then 8a: frame j after the step is adapted by
    // ln La = ln L1 + (1 - e^(-j/N)) (ln L2 - ln L1)  (Krawczyk et al. 2005,
    // in the log domain, one frame per step).
    const double N = 4;
    const ToneStats lo = two_levels(0.02), hi = two_levels(0.16);
    ToneAdaptation adapt(N);
    for (int i = 0; i < 3; ++i)
        adapt.next(lo);
    for (int j = 1; j <= 12; ++j) {
        const ToneStats s = adapt.next(hi);
        const double t = 1 - std::exp(-j / N);
        auto expect = [t](double a, double b) { return std::exp(std::log(a) + t * (std::log(b) - std::log(a))); };
        EXPECT_NEAR(s.log_average(), expect(lo.log_average(), hi.log_average()),
                    1e-9 * hi.log_average()) << j;
        EXPECT_NEAR(s.ymax, expect(lo.ymax, hi.ymax), 1e-9 * hi.ymax) << j;
        // Percentiles alike, within the histogram's bins (0.005 decades).
        for (double p : {25.0, 50.0, 75.0})
            EXPECT_NEAR(s.percentile(p), expect(lo.percentile(p), hi.percentile(p)),
                        0.025 * hi.percentile(p)) << j << " " << p;
    }
    // After about N frames most of the step is taken; after 3N nearly all.
    ToneAdaptation again(N);
    again.next(lo);
    ToneStats s;
    for (int j = 1; j <= 12; ++j)
        s = again.next(hi);
    EXPECT_NEAR(std::log(s.log_average() / lo.log_average()) / std::log(hi.log_average() / lo.log_average()),
                1 - std::exp(-3.0), 1e-9);
}
