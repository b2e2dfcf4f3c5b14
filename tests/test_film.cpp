// hdrfilter: the film against a plain evaluation of its definition, and
// pbrt's rules (footprint, table, crop, extent, alpha).
#include "hdrfilm/film.h"
#include "film_util.h"
#include "util.h"

#include <limits>
#include <random>

using namespace hdrfilm;
using namespace hdrfilm_test;

namespace {

const char* kFilters[] = {"box", "triangle", "gaussian", "mitchell", "sinc", "lanczos"};



// The definition, plainly in double: I = sum f L / sum f over the samples
// whose footprint holds the pixel, |i - (x - 0.5)| <= xw; with pbrt's table
// lookup when N > 0; pbrt's clamp and zero-weight rule.
std::vector<double> reference(const std::vector<float>& rec, int nch, int w, int h, const Filter& f,
                              int N, bool keep_negative)
{
    std::vector<double> num(size_t(w) * h * nch, 0.0), den(size_t(w) * h, 0.0);
    const double xw = f.xwidth(), yw = f.ywidth();
    for (size_t s = 0; s < rec.size(); s += 2 + nch) {
        const double dx = rec[s] - 0.5, dy = rec[s + 1] - 0.5;
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i) {
                if (std::abs(i - dx) > xw || std::abs(j - dy) > yw)
                    continue;
                double wt;
                if (N > 0) {
                    int ix = std::min(int(std::floor(std::abs(i - dx) * N / xw)), N - 1);
                    int iy = std::min(int(std::floor(std::abs(j - dy) * N / yw)), N - 1);
                    wt = float(f.eval((ix + 0.5) * xw / N, (iy + 0.5) * yw / N));
                } else {
                    wt = f.eval(i - dx, j - dy);
                }
                den[size_t(j) * w + i] += wt;
                for (int c = 0; c < nch; ++c)
                    num[(size_t(j) * w + i) * nch + c] += wt * rec[s + 2 + c];
            }
    }
    std::vector<double> out(num.size());
    const double peak = std::abs(f.eval(0, 0));
    for (size_t p = 0; p < den.size(); ++p)
        for (int c = 0; c < nch; ++c) {
            double v = std::abs(den[p]) >= Film::kMinWeight * peak ? num[p * nch + c] / den[p] : 0;
            out[p * nch + c] = keep_negative ? v : std::max(0.0, v);
        }
    return out;
}

OIIO::ImageBuf run_film(const std::vector<float>& rec, int nch, int w, int h, const Filter& f,
                        FilmParams p = {}, int threads = 0, int alpha = -1)
{
    p.xres = w, p.yres = h;
    Film film;
    std::string err;
    EXPECT_TRUE(film.init(p, f, nch, alpha, err)) << err;
    film.add_samples(rec.data(), rec.size() / (2 + nch), threads);
    std::vector<std::string> names;
    for (int c = 0; c < nch; ++c)
        names.push_back(c == alpha ? "A" : std::string(1, "RGBXYZ"[c % 6]));
    return film.image(names);
}

}  // namespace

TEST(Film, MatchesTheDefinitionForEveryFilterInTableAndExactModes)
{
    const int w = 14, h = 10;
    auto rec = random_samples(1500, w, h, 2, 3, [](float x, float y, int c) {
        return c == 0 ? std::sin(x) + 1.5f : y * 0.1f;
    });
    for (const char* name : kFilters)
        for (int N : {0, 16, 5}) {
            auto f = make(name);
            FilmParams p;
            p.table = N;
            p.keep_negative = true;
            OIIO::ImageBuf img = run_film(rec, 2, w, h, *f, p);
            auto ref = reference(rec, 2, w, h, *f, N, true);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    for (int c = 0; c < 2; ++c) {
                        double want = ref[(size_t(y) * w + x) * 2 + c];
                        ASSERT_NEAR(px(img, x, y, c), want, 1e-4 * std::abs(want) + 1e-5)
                            << name << " table " << N << " at " << x << "," << y;
                    }
        }
}

TEST(Film, OneSampleGivesTheFootprint)
{
    const float rec[] = {5.3f, 4.7f, 1.0f};
    for (const char* name : kFilters) {
        auto f = make(name);
        FilmParams p;
        p.table = 0;
        p.keep_negative = true;
        p.normalize = Normalize::Pbrt;
        OIIO::ImageBuf img = run_film(std::vector<float>(rec, rec + 3), 1, 12, 10, *f, p);
        // The default, stable: a pixel whose sums have collapsed against its
        // neighbours' (none, or on a negative lobe) takes theirs, the film
        // with the filter k * f (or k * k * f), one or two pixels wider: 1
        // wherever pbrt's is, 0 or 1 within two pixels of the footprint, 0
        // beyond.
        p.normalize = Normalize::Stable;
        OIIO::ImageBuf st = run_film(std::vector<float>(rec, rec + 3), 1, 12, 10, *f, p);
        const double dx = 5.3 - 0.5, dy = 4.7 - 0.5;
        for (int y = 0; y < 10; ++y)
            for (int x = 0; x < 12; ++x) {
                const bool in = std::abs(x - dx) <= f->xwidth() && std::abs(y - dy) <= f->ywidth()
                                && std::abs(f->eval(x - dx, y - dy)) >= Film::kMinWeight * f->eval(0, 0);
                ASSERT_EQ(px(img, x, y, 0), in ? 1.0f : 0.0f) << name << " " << x << "," << y;
                const bool near = std::abs(x - dx) <= f->xwidth() + 2 && std::abs(y - dy) <= f->ywidth() + 2;
                const float v = px(st, x, y, 0);
                if (in || !near)
                    ASSERT_EQ(v, in ? 1.0f : 0.0f) << name << " stable " << x << "," << y;
                else
                    ASSERT_TRUE(v == 0.0f || std::abs(v - 1.0f) < 1e-6f) << name << " stable " << x << "," << y << " " << v;
            }
    }
}

TEST(Film, UniformSamplesOfAConstantGiveTheConstant)
{
    auto rec = random_samples(20000, 16, 12, 3, 5, [](float, float, int c) { return 0.7f + 0.1f * c; });
    for (const char* name : kFilters)
        for (int N : {0, 16}) {
            auto f = make(name);
            FilmParams p;
            p.table = N;
            OIIO::ImageBuf img = run_film(rec, 3, 16, 12, *f, p);
            for (int y = 0; y < 12; ++y)
                for (int x = 0; x < 16; ++x)
                    for (int c = 0; c < 3; ++c)
                        ASSERT_NEAR(px(img, x, y, c), 0.7f + 0.1f * c, 2e-5) << name;
        }
}

TEST(Film, BoxOnDenseSamplesConvergesToPixelAverages)
{
    // A 32 x 32 grid of samples per pixel of L = sin(x) cos(y).
    const int w = 6, h = 5, k = 32;
    std::vector<float> rec;
    for (int j = 0; j < h * k; ++j)
        for (int i = 0; i < w * k; ++i) {
            float x = (i + 0.5f) / k, y = (j + 0.5f) / k;
            rec.insert(rec.end(), {x, y, std::sin(x) * std::cos(y)});
        }
    auto f = make("box");
    FilmParams p;
    p.keep_negative = true;
    OIIO::ImageBuf img = run_film(rec, 1, w, h, *f, p);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            // The exact average over [x, x+1] x [y, y+1].
            double avg = (std::cos(x) - std::cos(x + 1.0)) * (std::sin(y + 1.0) - std::sin(y));
            ASSERT_NEAR(px(img, x, y, 0), avg, 2e-4) << x << "," << y;
        }
}

TEST(Film, CropAndExtentFollowPbrt)
{
    auto f = make("mitchell");
    FilmParams p;
    p.xres = 17, p.yres = 9;
    p.crop[0] = 0.3, p.crop[1] = 0.7, p.crop[2] = 0.5, p.crop[3] = 0.51;
    Film film;
    std::string err;
    ASSERT_TRUE(film.init(p, *f, 3, -1, err)) << err;
    // start ceil(17 * 0.3) = 6, count ceil(11.9) - 6 = 6; y: ceil(4.5) = 5, max(1, 5 - 5) = 1.
    EXPECT_EQ(film.x_start(), 6);
    EXPECT_EQ(film.x_count(), 6);
    EXPECT_EQ(film.y_start(), 5);
    EXPECT_EQ(film.y_count(), 1);
    SampleExtent e = film.sample_extent();  // floor(6 + 0.5 - 2), ceil(6 + 0.5 + 6 + 2)
    EXPECT_EQ(e.x0, 4);
    EXPECT_EQ(e.x1, 15);
    EXPECT_EQ(e.y0, 3);
    EXPECT_EQ(e.y1, 9);
    int64_t zero_weight = -1;
    OIIO::ImageBuf img = film.image({"R", "G", "B"}, &zero_weight);
    EXPECT_EQ(img.spec().x, 6);
    EXPECT_EQ(img.spec().width, 6);
    EXPECT_EQ(img.spec().full_width, 17);
    EXPECT_EQ(img.spec().full_height, 9);
    EXPECT_EQ(zero_weight, 6);  // no samples yet: every pixel counted
}

TEST(Film, AlphaIsClampedAndPremultiplied)
{
    const float rec[] = {2.5f, 2.5f, 0.8f, 0.5f, 2.5f, 2.5f, 0.8f, 3.0f};
    auto f = make("box");
    FilmParams p;
    OIIO::ImageBuf pre = run_film(std::vector<float>(rec, rec + 4), 2, 4, 4, *f, p, 0, 1);
    EXPECT_FLOAT_EQ(px(pre, 2, 2, 1), 0.5f);
    EXPECT_FLOAT_EQ(px(pre, 2, 2, 0), 0.4f);  // premultiplied, as pbrt
    p.straight_alpha = true;
    OIIO::ImageBuf st = run_film(std::vector<float>(rec, rec + 4), 2, 4, 4, *f, p, 0, 1);
    EXPECT_FLOAT_EQ(px(st, 2, 2, 0), 0.8f);
    OIIO::ImageBuf clamped = run_film(std::vector<float>(rec + 4, rec + 8), 2, 4, 4, *f, p, 0, 1);
    EXPECT_FLOAT_EQ(px(clamped, 2, 2, 1), 1.0f);
}

TEST(Film, NegativeResultsAreClampedUnlessKept)
{
    const float rec[] = {2.5f, 2.5f, -0.3f};
    auto f = make("box");
    FilmParams p;
    EXPECT_EQ(px(run_film(std::vector<float>(rec, rec + 3), 1, 4, 4, *f, p), 2, 2, 0), 0.0f);
    p.keep_negative = true;
    EXPECT_FLOAT_EQ(px(run_film(std::vector<float>(rec, rec + 3), 1, 4, 4, *f, p), 2, 2, 0), -0.3f);
}

TEST(Film, ResultsDoNotDependOnTheThreadCount)
{
    auto rec = random_samples(50000, 40, 30, 3, 9, [](float x, float y, int c) { return x * y + c; });
    auto f = make("mitchell");
    OIIO::ImageBuf a = run_film(rec, 3, 40, 30, *f, {}, 1), b = run_film(rec, 3, 40, 30, *f, {}, 2);
    OIIO::ImageBuf c = run_film(rec, 3, 40, 30, *f, {}, 7);
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x)
            for (int ch = 0; ch < 3; ++ch) {
                ASSERT_EQ(px(a, x, y, ch), px(b, x, y, ch));
                ASSERT_EQ(px(a, x, y, ch), px(c, x, y, ch));
            }
}

TEST(Film, ScanlineBatchesOnAWideFilmMatchTheDefinitionForAnyThreadCount)
{
    // 3 channels (the 4-wide splat, under both normalisations), a film 7
    // tiles wide, 2 x 2 jittered samples a pixel in
    // scanline order, added in batches of 3000 records: each batch covers
    // a few rows, so the bands of columns are cut from its records.
    const int w = 200, h = 24;
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<float> rec;
    for (int y = -2; y < h + 2; ++y)
        for (int x = -2; x < w + 2; ++x)
            for (int k = 0; k < 4; ++k) {
                const float sx = x + (k % 2 + u(rng)) / 2, sy = y + (k / 2 + u(rng)) / 2;
                rec.insert(rec.end(), {sx, sy, 0.2f + hash01(x, y, 0), 0.01f * sx, 1.0f + 0.1f * sy});
            }
    for (const char* name : {"mitchell", "gaussian"}) {
        auto f = make(name);
        auto ref = reference(rec, 3, w, h, *f, 16, true);
        OIIO::ImageBuf first[2];
        for (int threads : {1, 2, 3})
            for (int m = 0; m < 2; ++m) {
                FilmParams p;
                p.xres = w, p.yres = h, p.keep_negative = true;
                p.normalize = m ? Normalize::Pbrt : Normalize::Stable;
                Film film;
                std::string err;
                ASSERT_TRUE(film.init(p, *f, 3, -1, err)) << err;
                const size_t n = rec.size() / 5;
                for (size_t i = 0; i < n; i += 3000)
                    film.add_samples(&rec[i * 5], std::min<size_t>(3000, n - i), threads);
                int64_t treated = -1;
                OIIO::ImageBuf img = film.image({"R", "G", "B"}, nullptr, &treated);
                EXPECT_EQ(treated, 0) << name;  // well-conditioned: stable is pbrt's
                for (int y = 0; y < h; ++y)
                    for (int x = 0; x < w; ++x)
                        for (int c = 0; c < 3; ++c) {
                            const double want = ref[(size_t(y) * w + x) * 3 + c];
                            ASSERT_NEAR(px(img, x, y, c), want, 1e-4 * std::abs(want) + 1e-5)
                                << name << " " << threads << " threads at " << x << "," << y;
                        }
                if (threads == 1)
                    first[m] = img;
                else
                    expect_same_pixels(img, first[m]);  // bit for bit, any thread count
                if (m == 1)
                    expect_same_pixels(img, first[0]);  // stable, well-conditioned, is pbrt's
            }
    }
}

TEST(Film, BadSamplesAreSkippedAndCounted)
{
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const std::vector<float> rec = {nan, 1, 1,  1, inf, 1,  1, 1, nan,  -50, 2, 1,
                                    2, 1e30f, 1,  -1e30f, 2, 1,  2.5f, 2.5f, 1};
    auto f = make("triangle");
    FilmParams p;
    p.xres = 5, p.yres = 5;
    Film film;
    std::string err;
    ASSERT_TRUE(film.init(p, *f, 1, -1, err));
    film.add_samples(rec.data(), rec.size() / 3);
    EXPECT_EQ(film.nonfinite(), 3);
    EXPECT_EQ(film.outside(), 3);
    EXPECT_EQ(px(film.image({"Y"}), 2, 2, 0), 1.0f);
}

TEST(Film, SumsPastFloatsRangeStayTheLargestFloat)
{
    // Two samples of 3e38 on one pixel (box): the pixel's float sum
    // overflows to Inf.  The image holds the largest value a float pixel
    // keeps (3e38), not black; in both normalisations; and never Inf.
    const float big = 3e38f;
    const std::vector<float> rec = {2.4f, 2.4f, big, 2.6f, 2.6f, big, 0.5f, 0.5f, 1.0f};
    for (Normalize norm : {Normalize::Pbrt, Normalize::Stable}) {
        auto f = make("box");
        FilmParams p;
        p.xres = 5, p.yres = 5, p.normalize = norm;
        Film film;
        std::string err;
        ASSERT_TRUE(film.init(p, *f, 1, -1, err));
        film.add_samples(rec.data(), rec.size() / 3);
        const OIIO::ImageBuf img = film.image({"Y"});
        EXPECT_EQ(px(img, 2, 2, 0), 3.0e38f);
        EXPECT_EQ(px(img, 0, 0, 0), 1.0f);
    }
}

TEST(Film, ImageModeIdentity)
{
    OIIO::ImageBuf src = make_image(13, 7, 3, [](int x, int y, int c) { return hash01(x, y, c) - 0.2f; });
    auto f = make("box");
    FilmParams p;
    p.xres = 13, p.yres = 7;
    p.keep_negative = true;
    Film film;
    std::string err;
    ASSERT_TRUE(film.init(p, *f, 3, -1, err));
    film.add_image(static_cast<const float*>(src.localpixels()), 13, 7, 1.0, 1.0);
    OIIO::ImageBuf out = film.image({"R", "G", "B"});
    for (int y = 0; y < 7; ++y)
        for (int x = 0; x < 13; ++x)
            for (int c = 0; c < 3; ++c)
                ASSERT_EQ(px(out, x, y, c), px(src, x, y, c));
}

TEST(Film, TakeImageIsTheImageAndEmptiesTheFilm)
{
    // A film taller than a block of rows (64), with a crop: take_image()
    // gives the image image() gives, bit for bit, and the film's blocks
    // back; init() starts the film again.
    auto rec = random_samples(200000, 70, 150, 3, 5, [](float x, float y, int c) { return x - y + c; });
    auto f = make("mitchell");
    FilmParams p;
    p.xres = 70, p.yres = 150, p.table = 16;
    p.crop[2] = 0.1, p.crop[3] = 0.95;
    Film film;
    std::string err;
    ASSERT_TRUE(film.init(p, *f, 3, -1, err)) << err;
    film.add_samples(rec.data(), rec.size() / 5, 2);
    int64_t z1 = -1, z2 = -1;
    const OIIO::ImageBuf a = film.image({"R", "G", "B"}, &z1);
    const OIIO::ImageBuf b = film.take_image({"R", "G", "B"}, &z2);
    EXPECT_EQ(z1, z2);
    EXPECT_EQ(b.roi(), a.roi());
    expect_same_pixels(a, b);
    ASSERT_TRUE(film.init(p, *f, 3, -1, err)) << err;
    film.add_samples(rec.data(), rec.size() / 5, 1);
    expect_same_pixels(film.take_image({"R", "G", "B"}), a);
}

// ---- --normalize stable (film.h: the neighbourhood fallback)

namespace {

const char* kNegativeLobed[] = {"mitchell", "sinc", "lanczos"};

OIIO::ImageBuf run_norm(const std::vector<float>& rec, int nch, int w, int h, const Filter& f,
                        Normalize norm, int table, int64_t* treated = nullptr, int alpha = -1,
                        bool straight = false)
{
    FilmParams p;
    p.xres = w, p.yres = h, p.table = table, p.normalize = norm;
    p.keep_negative = true, p.straight_alpha = straight;
    Film film;
    std::string err;
    EXPECT_TRUE(film.init(p, f, nch, alpha, err)) << err;
    film.add_samples(rec.data(), rec.size() / (2 + nch), 2);
    std::vector<std::string> names;
    for (int c = 0; c < nch; ++c)
        names.push_back(c == alpha ? "A" : std::string(1, "RGBXYZ"[c % 6]));
    return film.image(names, nullptr, treated);
}

// Jittered: k x k strata in every pixel of the sample extent.
std::vector<float> jittered(int k, int w, int h, double r, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<float> rec;
    const int m = int(std::ceil(r)) + 1;
    for (int y = -m; y < h + m; ++y)
        for (int x = -m; x < w + m; ++x)
            for (int b = 0; b < k; ++b)
                for (int a = 0; a < k; ++a) {
                    const float sx = x + (a + u(rng)) / k, sy = y + (b + u(rng)) / k;
                    rec.insert(rec.end(), {sx, sy, 0.1f + 0.9f * hash01(x, y, 0), 0.5f + 0.01f * sx});
                }
    return rec;
}

// The stable normalisation, plainly in double from its definition (film.h):
// pbrt's sums S, W per pixel; k1 = [1 2 1]^T [1 2 1] and k2 = [1 4 6 4 1]^T
// [1 4 6 4 1] over the pixels of the film around; Wn_i = (k_i * W) / (k_i * 1),
// r = W / Wn1, r1 = Wn1 / Wn2; t = smoothstep((kappa - r) / (kappa / 2)), t1
// likewise of r1.  Each level i's estimate: eps = kappa (k_i * |W|) / (k_i * 1),
// each neighbour's key y = (sum of its colour S) W / max(W^2, eps^2), m their
// median, s = |m| + the median of |y - m| + tau (tau = 10^-3 sum |sum S| / sum
// |W| over the film), rho = smoothstep((s / 4 - |y - m|) / (s / 8)); R_i = (sum k rho S) / (sum k rho W), A_i = (sum k rho W) / (k_i * W);
// T1 = 1 - (1 - t1) (1 - smooth(A_1)); L2 = (1 - smooth(A_2)) R_2 + smooth(A_2)
// (k2 * S) / (k2 * W); Q = (1 - T1) R_1 + T1 L2; I = (1 - t) S / W + t Q.
std::vector<double> stable_reference(const std::vector<float>& rec, int nch, int w, int h, const Filter& f,
                                     double kappa, std::vector<double>* ratio)
{
    std::vector<double> num(size_t(w) * h * nch, 0.0), den(size_t(w) * h, 0.0);
    for (size_t s = 0; s < rec.size(); s += 2 + nch) {
        const double dx = rec[s] - 0.5, dy = rec[s + 1] - 0.5;
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i) {
                if (std::abs(i - dx) > f.xwidth() || std::abs(j - dy) > f.ywidth())
                    continue;
                const double wt = f.eval(i - dx, j - dy);
                const size_t p = size_t(j) * w + i;
                den[p] += wt;
                for (int c = 0; c < nch; ++c)
                    num[p * nch + c] += wt * rec[s + 2 + c];
            }
    }
    auto smooth = [kappa](double r) {
        const double u = std::clamp((kappa - r) / (kappa / 2), 0.0, 1.0);
        return u * u * (3 - 2 * u);
    };
    auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        const size_t n = v.size();
        return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    };
    double tv = 0, tw = 0;
    for (size_t n = 0; n < den.size(); ++n) {
        double sum = 0;
        for (int c = 0; c < nch; ++c)
            sum += num[n * nch + c];
        tv += std::abs(sum), tw += std::abs(den[n]);
    }
    const double tau = 1e-3 * tv / tw;
    // Level R's robust estimate around (x, y) into q (its plain one into
    // plain), its A into A; sum k W and sum k into kw, ks.
    auto level = [&](int R, int x, int y, double& kw, double& ks, std::vector<double>& q,
                     std::vector<double>& plain, double& A) {
        const double k1[2][5] = {{0, 1, 2, 1, 0}, {1, 4, 6, 4, 1}};
        std::vector<size_t> at;
        std::vector<double> kk;
        double kaw = 0;
        kw = 0, ks = 0;
        for (int j = -R; j <= R; ++j)
            for (int i = -R; i <= R; ++i) {
                if (x + i < 0 || x + i >= w || y + j < 0 || y + j >= h)
                    continue;
                at.push_back(size_t(y + j) * w + x + i);
                kk.push_back(k1[R - 1][i + 2] * k1[R - 1][j + 2]);
                kw += kk.back() * den[at.back()], ks += kk.back(), kaw += kk.back() * std::abs(den[at.back()]);
            }
        const double eps = kappa * kaw / ks;
        std::vector<double> ys;
        for (size_t n : at) {
            double sum = 0;
            for (int c = 0; c < nch; ++c)
                sum += num[n * nch + c];
            ys.push_back(sum * den[n] / std::max(den[n] * den[n], eps * eps));
        }
        const double m = median(ys);
        std::vector<double> dev;
        for (double yv : ys)
            dev.push_back(std::abs(yv - m));
        const double sc = std::abs(m) + median(dev) + tau;
        double rw = 0;
        std::vector<double> rs(size_t(nch), 0.0);
        plain.assign(size_t(nch), 0.0);
        for (size_t a = 0; a < at.size(); ++a) {
            const double u = std::clamp((sc / 4 - dev[a]) / (sc / 8), 0.0, 1.0), rho = u * u * (3 - 2 * u);
            rw += kk[a] * rho * den[at[a]];
            for (int c = 0; c < nch; ++c) {
                rs[size_t(c)] += kk[a] * rho * num[at[a] * nch + c];
                plain[size_t(c)] += kk[a] * num[at[a] * nch + c];
            }
        }
        A = rw / kw;
        q.resize(size_t(nch));
        for (int c = 0; c < nch; ++c)
            q[size_t(c)] = rs[size_t(c)] / rw, plain[size_t(c)] /= kw;
    };
    std::vector<double> out(num.size(), 0.0);
    ratio->assign(den.size(), 1.0);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t p = size_t(y) * w + x;
            double kw1, ks1, kw2, ks2;
            std::vector<double> q1, q2, p1, p2;
            double A1, A2;
            level(1, x, y, kw1, ks1, q1, p1, A1);
            level(2, x, y, kw2, ks2, q2, p2, A2);
            // (The films of these tests have weight everywhere: the
            // neighbourhoods' sums are far from 0.)
            const double r = den[p] / (kw1 / ks1), r1 = (kw1 / ks1) / (kw2 / ks2);
            (*ratio)[p] = r;
            const double t = smooth(r), T1 = 1 - (1 - smooth(r1)) * (1 - smooth(A1)), s2 = smooth(A2);
            for (int c = 0; c < nch; ++c) {
                const double L2 = (s2 < 1 ? (1 - s2) * q2[size_t(c)] : 0.0) + s2 * p2[size_t(c)];
                const double Q = (T1 < 1 ? (1 - T1) * q1[size_t(c)] : 0.0) + T1 * L2;
                out[p * nch + c] = (t > 0 ? t * Q : 0.0) + (t < 1 ? (1 - t) * num[p * nch + c] / den[p] : 0.0);
            }
        }
    return out;
}

}  // namespace

TEST(FilmStable, FollowsItsDefinitionAtOneSamplePerPixel)
{
    const int w = 24, h = 20;
    int64_t total = 0;
    for (const char* name : kNegativeLobed) {
        auto f = make(name);
        auto rec = random_samples(w * h, w, h, 2, 21, [](float x, float, int c) { return c ? 0.3f : 0.1f + x / 24; });
        int64_t treated = 0;
        OIIO::ImageBuf img = run_norm(rec, 2, w, h, *f, Normalize::Stable, 0, &treated);
        std::vector<double> ratio;
        auto ref = stable_reference(rec, 2, w, h, *f, FilmParams().kappa, &ratio);
        int64_t want = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const double r = ratio[size_t(y) * w + x];
                want += r < FilmParams().kappa;
                if (std::abs(r - FilmParams().kappa) < 1e-3)
                    continue;  // float sums against double on the edge of a case
                for (int c = 0; c < 2; ++c) {
                    const double v = ref[(size_t(y) * w + x) * 2 + c];
                    ASSERT_NEAR(px(img, x, y, c), v, 2e-3 * std::abs(v) + 1e-4) << name << " " << x << "," << y;
                }
            }
        EXPECT_NEAR(double(treated), double(want), 2.0) << name;
        total += treated;
    }
    EXPECT_GT(total, 20);  // the case arises at 1 spp: the test tests it
}

TEST(FilmStable, IsPbrtBitForBitWhereWellConditioned)
{
    // Jittered 2x2 and 4x4 per pixel, table and exact: no pixel treated,
    // the image pbrt's.
    for (const char* name : kNegativeLobed)
        for (int k : {2, 4})
            for (int N : {16, 0}) {
                auto f = make(name);
                auto rec = jittered(k, 40, 30, f->xwidth(), 5 + k);
                int64_t treated = -1;
                OIIO::ImageBuf s = run_norm(rec, 2, 40, 30, *f, Normalize::Stable, N, &treated);
                OIIO::ImageBuf p = run_norm(rec, 2, 40, 30, *f, Normalize::Pbrt, N);
                EXPECT_EQ(treated, 0) << name << " " << k * k << " spp, table " << N;
                expect_same_pixels(s, p);
            }
}

TEST(FilmStable, ImageModeIsPbrtBitForBitForEveryFilter)
{
    // Resampling to 24 x 18 from 96 x 72 (4x down) .. 12 x 9 (2x up): no
    // pixel treated.  Then 8 x 6 .. 4 x 3 (3x .. 6x up), where the output
    // pixels' weight sums alternate with the input's grid: every pixel
    // whose own weights do not cancel, c = |sum w| / sum |w| >= kappa
    // (computed here from the grid with the film's weights: exact, or the
    // table's, entry i of N holding f((i + 0.5) width / N)), is still
    // pbrt's bit for bit.
    std::vector<std::string> filters(std::begin(kFilters), std::end(kFilters));
    for (const char* o : {"oiio:catmull-rom", "oiio:lanczos3", "oiio:sinc", "oiio:mitchell"})
        filters.push_back(o);
    const double kappa = FilmParams().kappa;
    int64_t strong = 0;
    for (const auto& name : filters)
        for (int sw : {96, 48, 36, 32, 24, 16, 12, 8, 6, 5, 4})
            for (int N : {16, 0}) {
                if (sw >= 12 && N == 0)
                    continue;
                const int sh = sw * 3 / 4;
                OIIO::ImageBuf src = make_image(sw, sh, 3, [](int x, int y, int c) { return 0.05f + hash01(x, y, c); });
                auto f = make(name);
                OIIO::ImageBuf out[2];
                int64_t treated = -1;
                for (int m = 0; m < 2; ++m) {
                    FilmParams p;
                    p.xres = 24, p.yres = 18, p.table = N;
                    p.normalize = m ? Normalize::Pbrt : Normalize::Stable;
                    Film film;
                    std::string err;
                    ASSERT_TRUE(film.init(p, *f, 3, -1, err)) << err;
                    film.add_image(src, 2);
                    out[m] = film.image({"R", "G", "B"}, nullptr, m ? nullptr : &treated);
                }
                if (sw >= 12) {
                    EXPECT_EQ(treated, 0) << name << " from " << sw;
                    expect_same_pixels(out[0], out[1]);
                    continue;
                }
                // 1-D conditioning of output index X over n input pixels of step s.
                auto cond = [&](int X, int n, double s, bool xaxis) {
                    const double width = xaxis ? f->xwidth() : f->ywidth();
                    double sum = 0, sabs = 0;
                    for (int i = 0; i < n; ++i) {
                        const double d = X - ((i + 0.5) * s - 0.5);
                        if (std::abs(d) > width)
                            continue;
                        const double e = N > 0 ? (std::min(int(std::abs(d) * N / width), N - 1) + 0.5) * width / N : d;
                        const double w1 = xaxis ? f->fx(e) : f->fy(e);
                        sum += w1, sabs += std::abs(w1);
                    }
                    return sabs > 0 ? std::abs(sum) / sabs : 0.0;
                };
                for (int y = 0; y < 18; ++y)
                    for (int x = 0; x < 24; ++x) {
                        const double c = cond(x, sw, 24.0 / sw, true) * cond(y, sh, 18.0 / sh, false);
                        if (c < kappa + 1e-6)
                            continue;
                        ++strong;
                        for (int ch = 0; ch < 3; ++ch)
                            ASSERT_EQ(px(out[0], x, y, ch), px(out[1], x, y, ch))
                                << name << " from " << sw << ", table " << N << " at " << x << "," << y << " c " << c;
                    }
            }
    EXPECT_GT(strong, 2000);
}

TEST(FilmStable, ImageModeTestNeedsTheWholeGrid)
{
    // 6 x 6 to 24 x 24 with mitchell (4x up): every output pixel's own
    // weights are of one sign, none treated, though their weight sums
    // alternate with the grid.  The same image after a sample (outside
    // the film), or with a NaN pixel (dropped), is not the grid alone:
    // the neighbourhood test alone, which treats them.
    auto f = make("mitchell");
    OIIO::ImageBuf src = make_image(6, 6, 3, [](int x, int y, int c) { return 0.05f + hash01(x, y, c); });
    auto treated_with = [&](int how) {
        FilmParams p;
        p.xres = 24, p.yres = 24;
        Film film;
        std::string err;
        EXPECT_TRUE(film.init(p, *f, 3, -1, err)) << err;
        OIIO::ImageBuf in = src;
        if (how == 1) {
            const float rec[] = {-50.0f, -50.0f, 1.0f, 1.0f, 1.0f};
            film.add_samples(rec, 1, 1);
        }
        if (how == 2) {
            float nan = std::numeric_limits<float>::quiet_NaN();
            in.setpixel(5, 5, &nan, 1);
        }
        film.add_image(in, 2);
        int64_t treated = -1;
        film.image({"R", "G", "B"}, nullptr, &treated);
        return treated;
    };
    EXPECT_EQ(treated_with(0), 0);
    EXPECT_GT(treated_with(1), 0);
    EXPECT_GT(treated_with(2), 0);
}

TEST(Film, ImageModeCountsEachNonFinitePixelOnce)
{
    // Bands of output rows read the input rows that can reach them, so the
    // rows near a band's edge are read by two bands: each NaN/Inf pixel is
    // still counted once (the -v line's "NaN/Inf, skipped"), whatever the
    // thread count, and the rest of the image is filtered.
    auto f = make("mitchell");
    OIIO::ImageBuf src = make_image(9, 12, 3, [](int x, int y, int c) { return 0.05f + hash01(x, y, c); });
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const int bad[][2] = {{0, 0}, {4, 3}, {8, 5}, {2, 6}, {3, 6}, {7, 11}};
    for (auto& b : bad)
        src.setpixel(b[0], b[1], (b[1] % 2) ? &inf : &nan, 1);
    for (int threads : {1, 2, 3, 5, 12}) {
        FilmParams p;
        p.xres = 27, p.yres = 36;
        Film film;
        std::string err;
        ASSERT_TRUE(film.init(p, *f, 3, -1, err)) << err;
        film.add_image(src, threads);
        EXPECT_EQ(film.nonfinite(), int64_t(std::size(bad))) << threads << " threads";
        EXPECT_EQ(film.samples(), int64_t(9 * 12));
    }
    // With a crop window, rows and columns beyond its reach count too.
    for (double y0 : {0.0, 0.4}) {
        FilmParams p;
        p.xres = 27, p.yres = 36;
        p.crop[0] = 0.3, p.crop[1] = 0.6, p.crop[2] = y0, p.crop[3] = y0 + 0.3;
        Film film;
        std::string err;
        ASSERT_TRUE(film.init(p, *f, 3, -1, err)) << err;
        film.add_image(src, 2);
        EXPECT_EQ(film.nonfinite(), int64_t(std::size(bad))) << "crop from y " << y0;
    }
}

TEST(FilmStable, IsContinuousAsASampleMoves)
{
    // A 5 x 5 film (exact mitchell), the pixel (2, 2) centred at (2.5, 2.5):
    // a weak sample near a corner of its footprint, one on the negative
    // lobe, and a third moving out along x from the centre through the
    // lobe, so that its sum w crosses 0 while its neighbours' does not.
    // Halving the step halves the stable image's largest change from step
    // to step, at every pixel (it is continuous); pbrt's division jumps
    // whatever the step.
    auto f = make("mitchell");
    auto worst = [&](Normalize m, int steps, int64_t* treated_steps) {
        double w = 0;
        std::vector<float> last;
        for (int k = 0; k <= steps; ++k) {
            const float d = 0.4f + 1.5f * float(k) / steps;
            const std::vector<float> rec = {2.5f + 0.95f, 2.5f + 0.95f, 0.2f, 2.5f - 1.5f, 2.5f, 0.9f,
                                            2.5f + d, 2.5f, 0.6f};
            int64_t treated = 0;
            OIIO::ImageBuf img = run_norm(rec, 1, 5, 5, *f, m, 0, &treated);
            std::vector<float> v(25);
            for (int y = 0; y < 5; ++y)
                for (int x = 0; x < 5; ++x)
                    v[size_t(y) * 5 + x] = px(img, x, y, 0);
            if (k > 0)
                for (size_t i = 0; i < v.size(); ++i)
                    w = std::max(w, double(std::abs(v[i] - last[i])));
            last = v;
            if (treated_steps)
                *treated_steps += treated;
        }
        return w;
    };
    int64_t treated_steps = 0;
    const double s1 = worst(Normalize::Stable, 16000, &treated_steps), s2 = worst(Normalize::Stable, 32000, nullptr);
    const double p1 = worst(Normalize::Pbrt, 16000, nullptr), p2 = worst(Normalize::Pbrt, 32000, nullptr);
    EXPECT_GT(treated_steps, 40);  // the path goes through treated states
    // Values 0.2 .. 0.9, steps of 1e-4 pixel: the steepest change on this
    // path (0.049 a step) is where a neighbour's value, near its own
    // cancellation, sweeps through the robust band about the median.
    EXPECT_LT(s1, 0.06);
    EXPECT_LT(s2, 0.6 * s1);       // and the jump shrinks with the step
    EXPECT_GT(p1, 1.0);            // pbrt's sum w crossing 0
    EXPECT_GT(p2, 1.0);
}

TEST(FilmStable, KeepsALightWithinTheFilterRadius)
{
    // A 10^4 disc of radius 2 on the gradient 0.1 + 0.9 x / 96, random
    // positions at 1 and 2 spp: every pixel whose footprint misses the disc
    // (and lies whole inside the sampled film) is within the issue's
    // bounds of the gradient at its centre, 0.5 and 0.25, under stable;
    // a treated pixel's neighbours whose footprints do reach the disc are
    // left out of its estimate.  pbrt's division is far off somewhere.
    const int n = 96;
    const double sx = 48.3, sy = 48.7;
    for (const char* name : kNegativeLobed) {
        auto f = make(name);
        const double R = std::max(f->xwidth(), f->ywidth());
        for (int spp : {1, 2})
            for (unsigned seed : {1u, 2u, 3u, 4u}) {
                auto rec = random_samples(spp * n * n, n, n, 1, seed + 10 * spp, [&](float x, float y, int) {
                    return std::hypot(x - sx, y - sy) <= 2 ? 1e4f : float(0.1 + 0.9 * x / n);
                });
                double worst[2] = {0, 0};
                for (int m = 0; m < 2; ++m) {
                    OIIO::ImageBuf img = run_norm(rec, 1, n, n, *f, m ? Normalize::Pbrt : Normalize::Stable, 16);
                    for (int y = int(R); y < n - int(R); ++y)
                        for (int x = int(R); x < n - int(R); ++x) {
                            const double cheb = std::max(std::abs(x + 0.5 - sx), std::abs(y + 0.5 - sy));
                            if (cheb - R <= 2)
                                continue;
                            const double want = 0.1 + 0.9 * (x + 0.5) / n;
                            worst[m] = std::max(worst[m], std::abs(px(img, x, y, 0) - want) / want);
                        }
                }
                EXPECT_LE(worst[0], spp == 1 ? 0.5 : 0.25) << name << " " << spp << " spp, seed " << seed;
                if (spp == 1) {
                    EXPECT_GT(worst[1], 0.5) << name << " seed " << seed;  // the case is a hard one
                }
            }
    }
}

TEST(FilmStable, AlphaAndColourTakeTheSameEstimator)
{
    // R equal to A in every sample: the straight results are equal
    // wherever treated, so premultiplied colour is A^2, consistent.
    auto f = make("sinc");
    auto rec = random_samples(16 * 16, 16, 16, 2, 3, [](float x, float y, int) { return hash01(int(x * 7), int(y * 5), 0); });
    for (size_t s = 0; s < rec.size(); s += 4)
        rec[s + 3] = rec[s + 2];
    int64_t treated = 0;
    OIIO::ImageBuf st = run_norm(rec, 2, 16, 16, *f, Normalize::Stable, 16, &treated, 1, true);
    OIIO::ImageBuf pre = run_norm(rec, 2, 16, 16, *f, Normalize::Stable, 16, nullptr, 1, false);
    EXPECT_GT(treated, 0);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            const float a = std::clamp(px(st, x, y, 0), 0.0f, 1.0f);
            ASSERT_EQ(std::clamp(px(st, x, y, 0), 0.0f, 1.0f), px(st, x, y, 1)) << x << "," << y;
            ASSERT_FLOAT_EQ(px(pre, x, y, 0), px(st, x, y, 0) * a) << x << "," << y;
        }
}

TEST(FilmStable, TakeImageAndAnyThreadCountGiveTheSameImage)
{
    // 1 spp on a film of three blocks of rows (64 each) and a crop: many
    // pixels treated, among them at the blocks' seams, where the fallback
    // reads rows of the block before and after.  image() on 1 and 2
    // threads and take_image() on 3 (which gives each block back once no
    // later row reads it) make the same image and counts, bit for bit.
    for (const char* name : kNegativeLobed) {
        auto f = make(name);
        auto rec = random_samples(90 * 170, 90, 170, 3, 13, [](float x, float y, int c) { return 0.1f + x / 90 + y / 170 + c; });
        FilmParams p;
        p.xres = 90, p.yres = 170, p.table = 16;
        p.crop[2] = 0.02, p.crop[3] = 0.99;
        Film film;
        std::string err;
        ASSERT_TRUE(film.init(p, *f, 3, -1, err)) << err;
        film.add_samples(rec.data(), rec.size() / 5, 2);
        int64_t z[3], t[3];
        const OIIO::ImageBuf a = film.image({"R", "G", "B"}, &z[0], &t[0], 1);
        const OIIO::ImageBuf b = film.image({"R", "G", "B"}, &z[1], &t[1], 2);
        const OIIO::ImageBuf c = film.take_image({"R", "G", "B"}, &z[2], &t[2], 3);
        EXPECT_GT(t[0], 100) << name;
        for (int i = 1; i < 3; ++i) {
            EXPECT_EQ(z[i], z[0]) << name;
            EXPECT_EQ(t[i], t[0]) << name;
        }
        expect_same_pixels(a, b);
        expect_same_pixels(a, c);
    }
}

TEST(FilmStable, TreatsOnlyFiltersWithNegativeLobes)
{
    // The stable normalisation applies where the filter (as tabulated, or
    // exactly) goes negative somewhere; a positive filter keeps pbrt's rule.
    EXPECT_TRUE(Film::has_negative_lobes(*make("sinc"), 16));
    EXPECT_TRUE(Film::has_negative_lobes(*make("lanczos"), 0));
    EXPECT_TRUE(Film::has_negative_lobes(*make("mitchell"), 16));
    EXPECT_FALSE(Film::has_negative_lobes(*make("triangle"), 0));
    EXPECT_FALSE(Film::has_negative_lobes(*make("gaussian"), 16));
    EXPECT_FALSE(Film::has_negative_lobes(*make("box"), 16));
    // Mitchell-Netravali with B = 1, C = 0 is the cubic B-spline: positive.
    FilterParams fp;
    fp.name = "mitchell", fp.B = 1, fp.C = 0;
    std::string err;
    auto bspline = Filter::create(fp, err);
    ASSERT_TRUE(bspline) << err;
    EXPECT_FALSE(Film::has_negative_lobes(*bspline, 16));
    EXPECT_FALSE(Film::has_negative_lobes(*bspline, 0));
}
