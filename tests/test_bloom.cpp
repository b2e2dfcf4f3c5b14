// hdrbloom against a brute-force evaluation of its definition.
#include "hdrfilm/bloom.h"
#include "hdrfilm/imageio.h"
#include "hdrfilm/memory.h"
#include "util.h"

using namespace hdrfilm;
using namespace hdrfilm_test;

namespace {

// The definition, written plainly in double: every pixel q of the image
// within the kernel's square (f is 0 beyond d).
OIIO::ImageBuf brute_glow(const OIIO::ImageBuf& src, double d, bool center)
{
    const int w = src.spec().width, h = src.spec().height;
    const int R = int(std::min(std::ceil(d), double(std::max(w, h)))), n = 2 * R + 1;
    std::vector<double> K(size_t(n) * n);
    for (int dy = -R; dy <= R; ++dy)
        for (int dx = -R; dx <= R; ++dx) {
            double r = std::hypot(double(dx), double(dy));
            K[size_t(dy + R) * n + dx + R] = r < d ? std::pow(1 - r / d, 4) : 0;
        }
    OIIO::ImageBuf out = src.copy(OIIO::TypeFloat);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double num[3] = {0, 0, 0}, den = 0;
            for (int qy = std::max(0, y - R); qy < std::min(h, y + R + 1); ++qy)
                for (int qx = std::max(0, x - R); qx < std::min(w, x + R + 1); ++qx) {
                    if (!center && qx == x && qy == y)
                        continue;
                    double f = K[size_t(qy - y + R) * n + (qx - x + R)];
                    den += f;
                    for (int c = 0; c < 3; ++c)
                        num[c] += f * px(src, qx, qy, c);
                }
            for (int c = 0; c < 3; ++c)
                px(out, x, y, c) = den > 0 ? float(num[c] / den) : px(src, x, y, c);
        }
    return out;
}

OIIO::ImageBuf glow(const OIIO::ImageBuf& src, double d, BloomMethod m, bool center = false)
{
    BloomParams p;
    p.radius_px = d;
    p.include_center = center;
    OIIO::ImageBuf g;
    EXPECT_TRUE(bloom_glow(g, src, p, m));
    return g;
}

// fast's machinery at the widest spacing these tests hold it to, d/32
// cells a radius (2 to 6), with its report: at the default tolerance the
// factor for d < 96 would be 1 (fft).
OIIO::ImageBuf fast_glow(const OIIO::ImageBuf& src, double d, BloomReport& rep, bool center = false)
{
    BloomParams p;
    p.radius_px = d;
    p.include_center = center;
    OIIO::ImageBuf g;
    EXPECT_TRUE(bloom_glow(g, src, p, BloomMethod::Fast, std::clamp(int(d / 32), 2, 6), &rep));
    return g;
}

// Largest |a - b| / max(|b|, floor) over the first three channels.
double max_rel(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, double floor = 1e-30)
{
    double worst = 0;
    for (int y = 0; y < a.spec().height; ++y)
        for (int x = 0; x < a.spec().width; ++x)
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, std::abs(px(a, x, y, c) - px(b, x, y, c))
                                            / std::max(std::abs(double(px(b, x, y, c))), floor));
    return worst;
}

OIIO::ImageBuf noisy(int w, int h)
{
    return make_image(w, h, 3, [](int x, int y, int c) { return 0.1f + hash01(x, y, c); });
}

}  // namespace

TEST(Bloom, ExactMethodsMatchTheDefinition)
{
    OIIO::ImageBuf img = noisy(29, 17);
    for (bool center : {false, true})
        for (double d : {1.5, 4.0, 9.7}) {
            OIIO::ImageBuf ref = brute_glow(img, d, center);
            EXPECT_LT(max_rel(glow(img, d, BloomMethod::Direct, center), ref), 1e-5) << d;
            EXPECT_LT(max_rel(glow(img, d, BloomMethod::FFT, center), ref), 1e-6) << d;
        }
}

TEST(Bloom, FastIsCloseToTheDefinition)
{
    // Reduction factor 2 and 3 (d/32), Keys' cubic splat and interpolation: within
    // 5e-4 on a busy image, with or without the centre.
    struct Case { int w, h; double d; };
    for (bool center : {false, true})
        for (Case k : {Case{150, 100, 70.0}, Case{120, 80, 110.0}}) {
            OIIO::ImageBuf img = noisy(k.w, k.h);
            OIIO::ImageBuf ref = brute_glow(img, k.d, center);
            BloomReport rep;
            OIIO::ImageBuf g = fast_glow(img, k.d, rep, center);
            EXPECT_GE(rep.factor, 2);
            EXPECT_LT(max_rel(g, ref), 5e-4) << k.d;
        }
}

TEST(Bloom, FastCorrectsTheNearFieldOfBrightPixels)
{
    // Lamps 20-40x the mean (not bright enough to be summed over the whole
    // disc) on a dim ground: next to each, the low-resolution path misses
    // the kernel's cusp by ~1e-2 of the glow; the near-field correction
    // brings every pixel within 1e-3.
    const int w = 160, h = 120;
    OIIO::ImageBuf img = make_image(w, h, 3, [](int x, int y, int c) {
        const bool lamp = (x % 23 == 5 && y % 17 == 3) || (x >= 70 && x < 74 && y >= 50 && y < 53);
        return lamp ? 4.0f + 2 * hash01(x, y, c) : 0.1f + 0.1f * hash01(x, y, c);
    });
    const double d = 96;
    OIIO::ImageBuf ref = brute_glow(img, d, false);
    BloomReport rep;
    OIIO::ImageBuf g = fast_glow(img, d, rep);
    EXPECT_EQ(rep.splatted, 0);
    EXPECT_GT(rep.near, 0);
    EXPECT_LT(max_rel(g, ref), 1e-3);
}

TEST(Bloom, DarkPixelsFarFromASunStayExact)
{
    // A sun 10^6 times the mean on a dim scene whose darkest pixels are
    // 1e-3 of the mean.
    const int w = 160, h = 96;
    OIIO::ImageBuf img = make_image(w, h, 3, [](int x, int y, int c) {
        bool sun = std::abs(x - 20) <= 1 && std::abs(y - 20) <= 1;
        if (sun)
            return 1e6f * 160 * 96 / 9;
        return x > 100 ? 1e-3f * (1 + hash01(x, y, c)) : 0.5f + 0.5f * hash01(x, y, c);
    });
    const double d = 30;
    OIIO::ImageBuf ref = brute_glow(img, d, false);
    // The exact methods to 1e-5 (a double-precision FFT, the sun summed
    // directly).
    for (BloomMethod m : {BloomMethod::Direct, BloomMethod::FFT}) {
        BloomParams p;
        p.radius_px = d;
        OIIO::ImageBuf g;
        ASSERT_TRUE(bloom_glow(g, img, p, m));
        double worst = 0, near = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const bool far = std::hypot(x - 20.0, y - 20.0) > d + 2;
                for (int c = 0; c < 3; ++c) {
                    double e = std::abs(px(g, x, y, c) - px(ref, x, y, c)) / px(ref, x, y, c);
                    (far ? worst : near) = std::max(far ? worst : near, e);
                }
            }
        EXPECT_LT(worst, 1e-5) << name_of(kBloomMethods, m);  // dark, far from the sun
        EXPECT_LT(near, 1e-5) << name_of(kBloomMethods, m);   // in the sun's glow
    }
}

TEST(Bloom, FastBesideASun)
{
    // fast at factor 2 (d/32): the sun summed exactly, the rest
    // within 1e-3, near the sun and far from it.
    const int w = 200, h = 120;
    OIIO::ImageBuf img = make_image(w, h, 3, [](int x, int y, int c) {
        bool sun = std::abs(x - 40) <= 1 && std::abs(y - 30) <= 1;
        return sun ? 1e6f * 200 * 120 / 9 : 0.5f + 0.5f * hash01(x, y, c);
    });
    const double d = 64;
    OIIO::ImageBuf ref = brute_glow(img, d, false);
    BloomReport rep;
    OIIO::ImageBuf g = fast_glow(img, d, rep);
    EXPECT_EQ(rep.factor, 2);
    EXPECT_EQ(rep.splatted, 9);
    EXPECT_LT(max_rel(g, ref), 1e-3);
}

TEST(Bloom, SmallRadiusGivesTheInputBack)
{
    OIIO::ImageBuf img = noisy(7, 5);
    for (BloomMethod m : {BloomMethod::Direct, BloomMethod::FFT, BloomMethod::Fast, BloomMethod::Auto}) {
        BloomParams p;
        p.radius_px = 0.8;  // no neighbour inside the disc
        p.method = m;
        OIIO::ImageBuf out;
        ASSERT_TRUE(bloom(out, img, p));
        for (int y = 0; y < 5; ++y)
            for (int x = 0; x < 7; ++x)
                for (int c = 0; c < 3; ++c)
                    ASSERT_FLOAT_EQ(px(out, x, y, c), px(img, x, y, c)) << name_of(kBloomMethods, m);
    }
}

TEST(Bloom, HardShapesMatchTheDefinition)
{
    struct Case { int w, h; double d; };
    for (Case k : {Case{1, 1, 5.0}, Case{1, 23, 6.0}, Case{23, 1, 6.0}, Case{9, 6, 40.0}}) {
        OIIO::ImageBuf img = make_image(k.w, k.h, 3, [](int x, int y, int c) {
            return (x + y + c) % 4 == 0 ? -0.25f : hash01(x, y, c);  // negatives too
        });
        OIIO::ImageBuf ref = brute_glow(img, k.d, false);
        for (BloomMethod m : {BloomMethod::Direct, BloomMethod::FFT}) {
            OIIO::ImageBuf g = glow(img, k.d, m);
            for (int y = 0; y < k.h; ++y)
                for (int x = 0; x < k.w; ++x)
                    for (int c = 0; c < 3; ++c) {
                        ASSERT_TRUE(std::isfinite(px(g, x, y, c)));
                        ASSERT_NEAR(px(g, x, y, c), px(ref, x, y, c), 1e-5)
                            << k.w << "x" << k.h << " " << name_of(kBloomMethods, m);
                    }
        }
    }
    // fast at factor d/32 (2 to 6) on thin and tiny images, d
    // beyond them.
    for (Case k : {Case{1, 1, 80.0}, Case{1, 200, 80.0}, Case{200, 1, 80.0}, Case{9, 6, 200.0},
                   Case{40, 30, 1e6}}) {
        OIIO::ImageBuf img = noisy(k.w, k.h);
        OIIO::ImageBuf ref = brute_glow(img, k.d, false);
        BloomReport rep;
        OIIO::ImageBuf g = fast_glow(img, k.d, rep);
        EXPECT_GE(rep.factor, 2);
        EXPECT_LT(max_rel(g, ref), 1e-3) << k.w << "x" << k.h;
    }
    OIIO::ImageBuf zero = make_image(12, 8, 3, [](int, int, int) { return 0.0f; });
    for (BloomMethod m : {BloomMethod::Direct, BloomMethod::FFT, BloomMethod::Fast})
        EXPECT_EQ(px(glow(zero, 5, m), 3, 3, 1), 0.0f);
}

TEST(Bloom, EnergyIsKeptWithTheCentreAndNoBorders)
{
    // Content only in the middle, at least 2d from every border.
    const int w = 90, h = 90;
    const double d = 12;
    OIIO::ImageBuf img = make_image(w, h, 3, [](int x, int y, int c) {
        return (x >= 30 && x < 60 && y >= 30 && y < 60) ? 1 + 10 * hash01(x, y, c) : 0.0f;
    });
    for (BloomMethod m : {BloomMethod::Direct, BloomMethod::FFT}) {
        OIIO::ImageBuf g = glow(img, d, m, true);
        for (int c = 0; c < 3; ++c) {
            double in = 0, out = 0;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    in += px(img, x, y, c), out += px(g, x, y, c);
            EXPECT_NEAR(out, in, 1e-5 * in) << name_of(kBloomMethods, m);
        }
    }
}

TEST(Bloom, BlendAlphaAndThreshold)
{
    OIIO::ImageBuf img = make_image(20, 10, 4, [](int x, int y, int c) {
        return c == 3 ? 0.5f : (x == 10 && y == 5 ? 50.0f : 0.2f);
    });
    BloomParams p;
    p.radius_px = 4;
    p.method = BloomMethod::Direct;
    OIIO::ImageBuf out, g;
    ASSERT_TRUE(bloom(out, img, p));
    ASSERT_TRUE(bloom_glow(g, img, p, BloomMethod::Direct));
    for (int x = 0; x < 20; ++x) {
        EXPECT_FLOAT_EQ(px(out, x, 5, 3), 0.5f);  // alpha as it was
        EXPECT_NEAR(px(out, x, 5, 0), 0.8 * px(img, x, 5, 0) + 0.2 * px(g, x, 5, 0), 1e-5);
    }
    // Below the threshold nothing glows: the output is the input.
    p.threshold = 100;
    ASSERT_TRUE(bloom(out, img, p));
    for (int x = 0; x < 20; ++x)
        EXPECT_EQ(px(out, x, 5, 0), px(img, x, 5, 0));
    // Above it, only the excess glows, added.
    p.threshold = 10;
    ASSERT_TRUE(bloom(out, img, p));
    EXPECT_GT(px(out, 11, 5, 0), px(img, 11, 5, 0));
    EXPECT_EQ(px(out, 0, 0, 0), px(img, 0, 0, 0));  // out of reach of the excess
}

TEST(Bloom, AutoStaysWithinItsTolerance)
{
    OIIO::ImageBuf img = noisy(200, 120);
    BloomParams p;
    p.radius = 0.3;
    p.method = BloomMethod::Auto;
    BloomReport rep;
    OIIO::ImageBuf out;
    ASSERT_TRUE(bloom(out, img, p, &rep));
    p.method = BloomMethod::Direct;
    OIIO::ImageBuf ref;
    ASSERT_TRUE(bloom(ref, img, p));
    double mean = 0, worst = 0;
    for (int y = 0; y < 120; ++y)
        for (int x = 0; x < 200; ++x) {
            mean += 0.2126 * px(img, x, y, 0) + 0.7152 * px(img, x, y, 1) + 0.0722 * px(img, x, y, 2);
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, double(std::abs(px(out, x, y, c) - px(ref, x, y, c))));
        }
    mean /= 200 * 120;
    EXPECT_LT(worst / mean, p.tolerance) << name_of(kBloomMethods, rep.used);
}

TEST(Bloom, AutoChoosesFastOnlyWithinItsTolerance)
{
    // A dim room with lamps (20-40x the mean) and one window 10^4 times it:
    // at d = 80 px and a tolerance of 2.5e-3 auto may take fast (factor 2)
    // when its sampled check passes, and then every pixel of the output is
    // within the tolerance.
    const int w = 256, h = 160;
    OIIO::ImageBuf img = make_image(w, h, 3, [](int x, int y, int c) {
        if (x >= 200 && x < 204 && y >= 30 && y < 34)
            return 2000.0f;
        const bool lamp = (x % 37 == 5 && y % 29 == 3);
        return lamp ? 4.0f + 2 * hash01(x, y, c) : 0.1f + 0.1f * hash01(x, y, c);
    });
    BloomParams p;
    p.radius_px = 80;
    p.tolerance = 2.5e-3;
    OIIO::ImageBuf out, ref;
    BloomReport rep;
    ASSERT_TRUE(bloom(out, img, p, &rep));
    EXPECT_EQ(rep.used, BloomMethod::Fast);
    EXPECT_EQ(rep.factor, 2);
    EXPECT_GT(rep.checked_error, 0.0);
    p.method = BloomMethod::Direct;
    ASSERT_TRUE(bloom(ref, img, p));
    double mean = 0, worst = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            mean += 0.212671 * px(img, x, y, 0) + 0.715160 * px(img, x, y, 1) + 0.072169 * px(img, x, y, 2);
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, double(std::abs(px(out, x, y, c) - px(ref, x, y, c))));
        }
    mean /= w * h;
    EXPECT_LT(worst / mean, p.tolerance);
    // A tolerance below fast's error sends auto to fft.
    p.method = BloomMethod::Auto;
    p.tolerance = rep.checked_error;
    ASSERT_TRUE(bloom(out, img, p, &rep));
    EXPECT_EQ(rep.used, BloomMethod::FFT);
}

// The blended outputs' largest difference, relative to the mean luminance
// of `img`: the unit of --tolerance.
double worst_of_mean(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, const OIIO::ImageBuf& img)
{
    const int w = img.spec().width, h = img.spec().height;
    double mean = 0, worst = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            mean += std::abs(0.212671 * px(img, x, y, 0) + 0.715160 * px(img, x, y, 1)
                             + 0.072169 * px(img, x, y, 2));
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, double(std::abs(px(a, x, y, c) - px(b, x, y, c))));
        }
    return worst / (mean / (double(w) * h));
}

TEST(Bloom, FastFactorFollowsTheTolerance)
{
    // fast's factor comes from d and the tolerance (d/k >= 48 cells at
    // 1e-3), whatever the image's size, so its error is the same fraction
    // of the glow at every size.  On data/courtyard.exr (1024x512, R = 0.2,
    // d = 102.4) the rule gives k = 2, within half the tolerance on every
    // pixel, and auto takes it.  The factor d/32 = 3, the rule before (as
    // at 8192x4096, R = 0.05, where d/32 = 6 made auto fall back to fft),
    // errs more than half the tolerance here: a factor chosen from d alone,
    // or a rule giving 3 or more at this d, fails this test.
    OIIO::ImageBuf img;
    std::string err;
    ASSERT_TRUE(read_image(source_path("data/courtyard.exr"), img, err)) << err;
    img = img.copy(OIIO::TypeFloat);
    BloomParams p;  // R = 0.2, weight 0.2, tolerance 1e-3
    OIIO::ImageBuf ref, out, fast3;
    p.method = BloomMethod::FFT;  // within 1e-6 of the definition
    ASSERT_TRUE(bloom(ref, img, p));
    p.method = BloomMethod::Auto;
    BloomReport rep;
    ASSERT_TRUE(bloom(out, img, p, &rep));
    EXPECT_EQ(rep.used, BloomMethod::Fast);
    EXPECT_EQ(rep.factor, 2);
    EXPECT_LT(2 * rep.checked_error, p.tolerance);
    EXPECT_LT(worst_of_mean(out, ref, img), p.tolerance / 2);
    // The glow at factor 3, blended as bloom() does, against the reference.
    ASSERT_TRUE(bloom_glow(fast3, img, p, BloomMethod::Fast, 3));
    for (int y = 0; y < 512; ++y)
        for (int x = 0; x < 1024; ++x)
            for (int c = 0; c < 3; ++c)
                px(fast3, x, y, c) = float(0.8 * px(img, x, y, c) + 0.2 * px(fast3, x, y, c));
    EXPECT_GT(worst_of_mean(fast3, ref, img), p.tolerance / 2);
    // A tenth of the tolerance: d/k >= 48 sqrt(10) = 152 cells, so k = 1:
    // fast is fft.
    p.tolerance = 1e-4;
    p.method = BloomMethod::Fast;
    ASSERT_TRUE(bloom(out, img, p, &rep));
    EXPECT_EQ(rep.factor, 1);
}

TEST(Bloom, RepeatedRunsAgreeBitForBit)
{
    // Threads share the FFT's passes out: the same input must give the same
    // bits every time, on thin images (a 1-point transform on one axis) and
    // ordinary ones alike.
    const OIIO::ImageBuf big = noisy(96, 64);
    for (auto [w, h] : {std::pair{1, 23}, std::pair{23, 1}, std::pair{29, 17}}) {
        OIIO::ImageBuf img = noisy(w, h);
        const OIIO::ImageBuf first = glow(img, 6, BloomMethod::FFT);
        for (int run = 0; run < 300; ++run) {
            glow(big, 20, BloomMethod::FFT);  // other sizes in between
            const OIIO::ImageBuf again = glow(img, 6, BloomMethod::FFT);
            ASSERT_EQ(max_rel(again, first), 0.0) << w << "x" << h << ", run " << run;
        }
    }
}

TEST(Bloom, RoiIsTheFullResultInsideAndTheSourceOutside)
{
    // The glow is that of the whole image; only the ROI's pixels change.
    // Alpha stays, whatever the ROI.  With the origin off (0, 0), the
    // pixels are those at (0, 0), moved.
    const int w = 160, h = 100;
    OIIO::ImageBuf img = make_image(w, h, 4, [](int x, int y, int c) {
        return c == 3 ? 0.5f : 0.1f + hash01(x, y, c) + (x == 30 && y == 20 ? 100.0f : 0.0f);
    });
    const OIIO::ImageBuf at0 = img.copy(OIIO::TypeFloat);
    img.set_origin(-7, 5);
    const OIIO::ROI roi(20, 90, 10, 60);  // in image coordinates: x -7..152, y 5..104
    BloomParams p;
    p.radius_px = 70;
    p.tolerance = 3e-3;  // fast at factor 2
    for (const auto& m : kBloomMethods) {
        p.method = m.value;
        OIIO::ImageBuf full, part, inplace = img.copy(OIIO::TypeFloat), gfull, gpart, full0;
        BloomReport rfull, rpart;
        ASSERT_TRUE(bloom(full, img, p, &rfull));
        ASSERT_TRUE(bloom(full0, at0, p));
        ASSERT_TRUE(bloom(part, img, p, &rpart, roi));
        ASSERT_TRUE(bloom(inplace, inplace, p, nullptr, roi));
        ASSERT_TRUE(bloom_glow(gfull, img, p, m.value));
        ASSERT_TRUE(bloom_glow(gpart, img, p, m.value, 0, nullptr, roi));
        EXPECT_EQ(rpart.used, rfull.used) << m.name;
        if (m.value == BloomMethod::Fast) {
            EXPECT_EQ(rfull.factor, 2);
        }
        EXPECT_EQ(part.roi(), img.roi());
        int changed = 0;
        for (int y = img.ybegin(); y < img.yend(); ++y)
            for (int x = img.xbegin(); x < img.xend(); ++x) {
                const bool in = x >= roi.xbegin && x < roi.xend && y >= roi.ybegin && y < roi.yend;
                for (int c = 0; c < 4; ++c) {
                    const float want = in ? px(full, x, y, c) : px(img, x, y, c);
                    const float gwant = in ? px(gfull, x, y, c) : px(img, x, y, c);
                    ASSERT_EQ(px(part, x, y, c), want) << m.name << " " << x << "," << y << "," << c;
                    ASSERT_EQ(px(inplace, x, y, c), want) << m.name << " " << x << "," << y;
                    ASSERT_EQ(px(gpart, x, y, c), gwant) << m.name << " " << x << "," << y;
                    changed += px(part, x, y, c) != px(img, x, y, c);
                    ASSERT_EQ(px(full, x, y, c), px(full0, x + 7, y - 5, c)) << m.name;
                }
            }
        EXPECT_GT(changed, 3 * 60 * 40) << m.name;  // the ROI did glow
    }
    // A ROI partly outside the image is clipped to it.
    OIIO::ImageBuf a, b;
    p.method = BloomMethod::FFT;
    ASSERT_TRUE(bloom(a, img, p, nullptr, OIIO::ROI(100, 400, -50, 30)));
    ASSERT_TRUE(bloom(b, img, p));
    for (int x = img.xbegin(); x < img.xend(); ++x)
        EXPECT_EQ(px(a, x, 20, 0), x >= 100 ? px(b, x, 20, 0) : px(img, x, 20, 0)) << x;
}

TEST(Bloom, ErrorsNameTheFunction)
{
    BloomParams p;
    OIIO::ImageBuf out;
    OIIO::ImageBuf half(OIIO::ImageSpec(8, 8, 3, OIIO::TypeHalf));
    EXPECT_FALSE(bloom(out, half, p));
    EXPECT_EQ(out.geterror().rfind("bloom: needs float pixels in memory", 0), 0u);
    EXPECT_FALSE(bloom_glow(out, OIIO::ImageBuf(), p, BloomMethod::Direct));
    EXPECT_EQ(out.geterror(), "bloom_glow: no source image");
}

// A luminance image (channels.h) glows as its grey R = G = B = Y does, bit
// for bit; the channels after it are untouched.
TEST(Bloom, LuminanceImageGlowsAsItsGrey)
{
    auto v = [](int x, int y) { return (x == 5 && y == 3) ? 40.0f : 0.1f * ((x + y) % 3); };
    OIIO::ImageBuf y = make_image(24, 12, 2, [&](int x, int yy, int c) { return c ? -2.0f : v(x, yy); });
    y.specmod().channelnames = {"Y", "Z"};
    OIIO::ImageBuf grey = make_image(24, 12, 3, [&](int x, int yy, int) { return v(x, yy); });
    for (BloomMethod m : {BloomMethod::Direct, BloomMethod::FFT}) {
        BloomParams p;
        p.method = m;
        p.radius_px = 5;
        OIIO::ImageBuf a, b;
        ASSERT_TRUE(bloom(a, y, p)) << a.geterror();
        ASSERT_TRUE(bloom(b, grey, p)) << b.geterror();
        for (int j = 0; j < 12; ++j)
            for (int i = 0; i < 24; ++i) {
                EXPECT_EQ(px(a, i, j, 0), px(b, i, j, 0));
                EXPECT_EQ(px(a, i, j, 1), -2.0f);
            }
        EXPECT_GT(px(a, 7, 3, 0), v(7, 3) * 0.8f + 0.01f);  // the glow reached it
    }
}

namespace {

// The definition at one pixel, in double (as brute_glow).
void brute_at(const OIIO::ImageBuf& src, double d, int x, int y, double out[3])
{
    const int w = src.spec().width, h = src.spec().height, R = int(std::ceil(d));
    double num[3] = {0, 0, 0}, den = 0;
    for (int qy = std::max(0, y - R); qy < std::min(h, y + R + 1); ++qy)
        for (int qx = std::max(0, x - R); qx < std::min(w, x + R + 1); ++qx) {
            const double r = std::hypot(double(qx - x), double(qy - y));
            if ((qx == x && qy == y) || !(r < d))
                continue;
            const double f = std::pow(1 - r / d, 4);
            den += f;
            for (int c = 0; c < 3; ++c)
                num[c] += f * px(src, qx, qy, c);
        }
    for (int c = 0; c < 3; ++c)
        out[c] = num[c] / den;
}

}  // namespace

TEST(Bloom, LongStripsMatchTheDefinition)
{
    // The shapes of a big frame's passes at a size a test can afford: rows
    // of 4096 (the FFT's long rows, fast's long cell rows) and columns of
    // 4096 (the column passes), d = 0.2 * 4096 / 2 = 410 px reaching far
    // beyond the strip's width.  A gradient, noise and two suns (summed
    // exactly by both methods).  Checked at sampled pixels: along the strip,
    // across it, the ends and about the suns.
    for (auto [w, h] : {std::pair{4096, 64}, std::pair{64, 4096}}) {
        OIIO::ImageBuf img = make_image(w, h, 3, [w = w](int x, int y, int c) {
            const int a = w > 64 ? x : y;
            return 0.2f + a / 4096.0f + 0.5f * hash01(x, y, c);
        });
        const int sx[2] = {w > 64 ? 1000 : 10, w > 64 ? 3000 : 50};
        const int sy[2] = {w > 64 ? 10 : 1000, w > 64 ? 50 : 3000};
        for (int i = 0; i < 2; ++i)
            for (int c = 0; c < 3; ++c)
                px(img, sx[i], sy[i], c) = 3e5f * (i + 1);
        std::vector<std::pair<int, int>> pts;
        for (int i = 0; i < 64; ++i)
            for (int j : {0, 31, 63}) {
                const int a = int((i + 0.5) * 4096 / 64);
                pts.emplace_back(w > 64 ? a : j, w > 64 ? j : a);
            }
        pts.emplace_back(0, 0), pts.emplace_back(w - 1, h - 1);
        for (int i = 0; i < 2; ++i)
            for (int o : {1, 5, 40, 300})
                pts.emplace_back(std::min(sx[i] + (w > 64 ? o : 0), w - 1),
                                 std::min(sy[i] + (w > 64 ? 0 : o), h - 1));
        BloomParams p;
        for (BloomMethod m : {BloomMethod::FFT, BloomMethod::Fast, BloomMethod::Auto}) {
            OIIO::ImageBuf g;
            BloomReport rep;
            ASSERT_TRUE(bloom_glow(g, img, p, m, 0, &rep));
            EXPECT_NEAR(bloom_radius_px(p, w, h), 409.6, 1e-9);
            double worst = 0;
            for (auto [x, y] : pts) {
                double want[3];
                brute_at(img, 409.6, x, y, want);
                for (int c = 0; c < 3; ++c)
                    worst = std::max(worst, std::abs(px(g, x, y, c) - want[c]) / std::abs(want[c]));
            }
            const double bound = m == BloomMethod::FFT ? 1e-6 : 1e-3;
            EXPECT_LT(worst, bound) << w << "x" << h << " " << name_of(kBloomMethods, m)
                                    << " (used " << name_of(kBloomMethods, rep.used) << ")";
            if (m == BloomMethod::Fast) {
                EXPECT_GE(rep.factor, 2);
            }
            if (m != BloomMethod::Auto) {
                EXPECT_EQ(rep.splatted, 2) << name_of(kBloomMethods, m);
            }
        }
    }
}

TEST(Bloom, RefusedOverTheMemoryLimitBeforeAllocating)
{
    // --max-memory (memory.h): each method weighs what it would allocate;
    // over the limit, false and one line saying how much it needs.
    OIIO::ImageBuf img = noisy(256, 128);
    BloomParams p;
    const int64_t before = memory_limit();
    set_memory_limit(1 << 20);  // 1 MiB: less than the frame's 384 KiB plus its glow
    for (BloomMethod m : {BloomMethod::Direct, BloomMethod::FFT, BloomMethod::Fast, BloomMethod::Auto}) {
        OIIO::ImageBuf out;
        p.method = m;
        EXPECT_FALSE(bloom(out, img, p)) << name_of(kBloomMethods, m);
        const std::string e = out.geterror();
        EXPECT_EQ(e.rfind("bloom: needs ", 0), 0u) << e;
        EXPECT_NE(e.find("for a 256x128 frame by "), std::string::npos) << e;
        EXPECT_NE(e.find("more than --max-memory 1 MiB"), std::string::npos) << e;
        EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    }
    set_memory_limit(64 << 20);
    OIIO::ImageBuf out;
    EXPECT_TRUE(bloom(out, img, p));
    set_memory_limit(before);
}
