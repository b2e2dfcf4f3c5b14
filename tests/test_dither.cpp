// hdrdither: quantization properties of every method.
#include "hdrfilm/dither.h"
#include "util.h"

#include <cfloat>
#include <cmath>
#include <cstring>
#include <iterator>
#include <set>

using namespace hdrfilm;
using namespace hdrfilm_test;

namespace {

const DitherMethod kDithering[] = {DitherMethod::Uniform, DitherMethod::TPDF,
                                   DitherMethod::Ordered, DitherMethod::BlueNoise,
                                   DitherMethod::FloydSteinberg};

OIIO::ImageBuf run(const OIIO::ImageBuf& src, DitherMethod m, int maxv = 255,
                   uint64_t seed = 1, int nthreads = 0)
{
    DitherParams p;
    p.method = m;
    p.max_value = maxv;
    p.seed = seed;
    OIIO::ImageBuf dst;
    EXPECT_TRUE(dither(dst, src, p, {}, nthreads));
    return dst;
}

double mean_code(const OIIO::ImageBuf& img, int c, int maxv)
{
    double s = 0;
    const int w = img.spec().width, h = img.spec().height;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            s += px(img, x, y, c) * maxv;
    return s / (double(w) * h);
}

}  // namespace

TEST(Dither, OutputIsIntegerCodeValuesInRange)
{
    OIIO::ImageBuf src = make_image(64, 32, 3, [](int x, int y, int c) {
        return 1.4f * hash01(x, y, c) - 0.2f;  // some below 0, some above 1
    });
    for (int maxv : {255, 1023, 65535})
        for (DitherMethod m : kDithering) {
            OIIO::ImageBuf out = run(src, m, maxv);
            for (int y = 0; y < 32; ++y)
                for (int x = 0; x < 64; ++x)
                    for (int c = 0; c < 3; ++c) {
                        float q = px(out, x, y, c) * maxv;
                        ASSERT_NEAR(q, std::round(q), 1e-3 * (maxv / 255.0));
                        ASSERT_GE(q, 0.0f);
                        ASSERT_LE(q, maxv + 1e-3f);
                    }
        }
}

// Colour and alpha are quantized, data channels (channels.h) kept bit for
// bit, by every method; a luminance image's Y is colour.
TEST(Dither, DataChannelsAreUntouched)
{
    for (auto m : {DitherMethod::BlueNoise, DitherMethod::FloydSteinberg, DitherMethod::None}) {
        OIIO::ImageBuf img = make_image(16, 8, 4, [](int x, int y, int c) {
            return c == 3 ? 0.123456f * (x + y) : 0.01f * (x + c) + 0.3f;
        });
        img.specmod().channelnames = {"Y", "A", "Z", "depth.V"};
        img.specmod().alpha_channel = 1;
        const OIIO::ImageBuf in = img.copy(OIIO::TypeFloat);
        DitherParams p;
        p.method = m;
        ASSERT_TRUE(dither(img, img, p)) << img.geterror();
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 16; ++x) {
                for (int c = 0; c < 2; ++c) {
                    const float q = px(img, x, y, c) * 255.0f;
                    EXPECT_EQ(q, std::round(q));
                }
                EXPECT_EQ(px(img, x, y, 2), px(in, x, y, 2));
                EXPECT_EQ(px(img, x, y, 3), px(in, x, y, 3));
            }
        OIIO::ImageBuf out;  // not in place: the same
        ASSERT_TRUE(dither(out, in, p)) << out.geterror();
        EXPECT_EQ(px(out, 5, 3, 3), px(in, 5, 3, 3));
        EXPECT_EQ(px(out, 5, 3, 0), px(img, 5, 3, 0));
    }
}

// An image whose every channel is quantized goes through the row loop
// (lib/dither.cpp: a row's noise first, then one vectorized pass); one with
// a data channel through the per-value one.  Both are quantize(v + noise)
// / max: the colour channels agree bit for bit, on hard values too (NaN,
// Inf, +-FLT_MAX, denormals, -0, values past [0, 1]), for every method and
// depth, and in place.
TEST(Dither, RowLoopIsThePerValueLoop)
{
    const float hard[] = {NAN, INFINITY, -INFINITY, FLT_MAX, -FLT_MAX, 1e-42f, -1e-42f, 0.0f, -0.0f,
                          1.0f, 2.0f, 2.5f, -1.0f, -2.0f, 0.5f, 0.999f, 1e-5f, 0.5f / 255, -0.5f / 255};
    const int w = 53, h = 9;
    auto value = [&](int x, int y, int c) {
        const uint32_t k = uint32_t(x * 7 + y * 131 + c * 17);
        return k % 3 == 0 ? hard[k % std::size(hard)] : 1.5f * hash01(x, y, c) - 0.25f;
    };
    OIIO::ImageBuf rgb = make_image(w, h, 3, value);
    OIIO::ImageBuf rgbz = make_image(w, h, 4, [&](int x, int y, int c) { return c < 3 ? value(x, y, c) : 9.0f; });
    rgbz.specmod().channelnames = {"R", "G", "B", "Z"};
    rgbz.specmod().alpha_channel = -1;  // Z: a data channel, so the per-value loop
    for (DitherMethod m : {DitherMethod::None, DitherMethod::Uniform, DitherMethod::TPDF,
                           DitherMethod::Ordered, DitherMethod::BlueNoise})
        for (int maxv : {255, 1023, 65535})
            for (float amplitude : {0.5f, 3.0f}) {
                SCOPED_TRACE(std::string(dither_method_name(m)) + " " + std::to_string(maxv) + " "
                             + std::to_string(amplitude));
                DitherParams p;
                p.method = m;
                p.max_value = maxv;
                p.amplitude = amplitude;
                p.seed = 11;
                OIIO::ImageBuf a, b, in_place = rgb.copy(OIIO::TypeFloat);
                ASSERT_TRUE(dither(a, rgb, p));
                ASSERT_TRUE(dither(b, rgbz, p));
                ASSERT_TRUE(dither(in_place, in_place, p));
                for (int y = 0; y < h; ++y)
                    for (int x = 0; x < w; ++x)
                        for (int c = 0; c < 3; ++c) {
                            const float va = px(a, x, y, c), vb = px(b, x, y, c);
                            ASSERT_EQ(std::memcmp(&va, &vb, 4), 0) << x << " " << y << " " << c << ": " << va
                                                                   << " against " << vb;
                            ASSERT_EQ(px(in_place, x, y, c), va);
                            ASSERT_TRUE(std::isfinite(va));
                        }
            }
}

TEST(Dither, MeanOfConstantFieldIsPreserved)
{
    for (float code : {100.3f, 37.77f, 200.5f, 128.0f, 12.1f}) {
        OIIO::ImageBuf src = make_image(256, 256, 3, [&](int, int, int) { return code / 255.0f; });
        for (DitherMethod m : kDithering) {
            OIIO::ImageBuf out = run(src, m);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(mean_code(out, c, 255), code, 0.02)
                    << dither_method_name(m) << " at " << code;
        }
        // Without dither the mean is the rounded value.
        OIIO::ImageBuf none = run(src, DitherMethod::None);
        EXPECT_NEAR(mean_code(none, 0, 255), std::round(code), 1e-4);
    }
}

TEST(Dither, NoBandingOnASlowGradient)
{
    // 0.30 .. 0.31 over 1024 pixels: 2.55 code values, bands ~400 px wide.
    const int w = 1024, h = 64;
    OIIO::ImageBuf src = make_image(w, h, 1, [&](int x, int, int) {
        return 0.30f + 0.01f * x / (w - 1);
    });
    // RMS of the quantization error seen through a 32x32 box (the eye's
    // low-pass), in code values.
    auto lowpass_error = [&](const OIIO::ImageBuf& out) {
        double sum2 = 0;
        int n = 0;
        for (int by = 0; by + 32 <= h; by += 32)
            for (int bx = 0; bx + 32 <= w; bx += 8) {
                double e = 0;
                for (int y = by; y < by + 32; ++y)
                    for (int x = bx; x < bx + 32; ++x)
                        e += (px(out, x, y, 0) - px(src, x, y, 0)) * 255.0;
                e /= 1024;
                sum2 += e * e;
                ++n;
            }
        return std::sqrt(sum2 / n);
    };
    double banded = lowpass_error(run(src, DitherMethod::None));
    EXPECT_GT(banded, 0.2);  // the undithered error is a visible sawtooth
    for (DitherMethod m : kDithering)
        EXPECT_LT(lowpass_error(run(src, m)), 0.1 * banded) << dither_method_name(m);
}

TEST(Dither, FloydSteinbergConservesTheTotal)
{
    OIIO::ImageBuf src = make_image(123, 77, 3, [](int x, int y, int c) {
        return 0.05f + 0.9f * hash01(x, y, c);
    });
    OIIO::ImageBuf out = run(src, DitherMethod::FloydSteinberg);
    for (int c = 0; c < 3; ++c) {
        double in = 0, sum = 0;
        for (int y = 0; y < 77; ++y)
            for (int x = 0; x < 123; ++x) {
                in += px(src, x, y, c) * 255.0;
                sum += std::round(px(out, x, y, c) * 255.0);
            }
        // Only the last pixel's error (< 1/2) leaves the image; float
        // accumulation adds a little.
        EXPECT_NEAR(sum, in, 0.6) << c;
    }
}

TEST(Dither, SameSeedSameBytesAnyThreadCount)
{
    OIIO::ImageBuf src = make_image(131, 67, 3, [](int x, int y, int c) { return hash01(x, y, c); });
    for (DitherMethod m : kDithering) {
        OIIO::ImageBuf a = run(src, m, 255, 42, 1), b = run(src, m, 255, 42, 2);
        for (int y = 0; y < 67; ++y)
            for (int x = 0; x < 131; ++x)
                for (int c = 0; c < 3; ++c)
                    ASSERT_EQ(px(a, x, y, c), px(b, x, y, c)) << dither_method_name(m);
    }
    // A different seed changes the random noise.
    OIIO::ImageBuf a = run(src, DitherMethod::TPDF, 255, 1), b = run(src, DitherMethod::TPDF, 255, 2);
    int diff = 0;
    for (int y = 0; y < 67; ++y)
        for (int x = 0; x < 131; ++x)
            diff += px(a, x, y, 0) != px(b, x, y, 0);
    EXPECT_GT(diff, 100);
    EXPECT_NE(seed_from_string("a.png"), seed_from_string("b.png"));
    // The seed is 64-bit FNV-1a of the name, so that a name gives the same
    // noise in every version: the published test vectors (Fowler, Noll, Vo).
    EXPECT_EQ(seed_from_string(""), 0xcbf29ce484222325ull);
    EXPECT_EQ(seed_from_string("a"), 0xaf63dc4c8601ec8cull);
    EXPECT_EQ(seed_from_string("foobar"), 0x85944171f73967e8ull);
}

TEST(BlueNoise, ShippedTableIsTheGeneratorsOutput)
{
    EXPECT_EQ(blue_noise_mask(), make_blue_noise_mask());
}

TEST(BlueNoise, MaskIsAPermutationWithoutLowFrequencies)
{
    const auto& mask = blue_noise_mask();
    const int S = kBlueNoiseSize, N = S * S;
    ASSERT_EQ(int(mask.size()), N);
    std::set<int> ranks(mask.begin(), mask.end());
    EXPECT_EQ(int(ranks.size()), N);
    EXPECT_EQ(*ranks.begin(), 0);
    EXPECT_EQ(*ranks.rbegin(), N - 1);
    // Thresholded at any level, the dots are spread evenly: the count in
    // every 4x4 window (toroidal) varies much less than for white noise
    // (binomial variance 16 p (1-p)).
    for (int level : {N / 8, N / 4, N / 2, 3 * N / 4}) {
        const double p = double(level) / N;
        double var = 0;
        for (int y = 0; y < S; ++y)
            for (int x = 0; x < S; ++x) {
                int n = 0;
                for (int dy = 0; dy < 4; ++dy)
                    for (int dx = 0; dx < 4; ++dx)
                        n += mask[((y + dy) % S) * S + (x + dx) % S] < level;
                var += (n - 16 * p) * (n - 16 * p);
            }
        var /= N;
        EXPECT_LT(var, 0.25 * 16 * p * (1 - p)) << "level " << level;
    }
}
