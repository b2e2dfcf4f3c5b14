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
        OIIO::ImageBuf img = run_film(std::vector<float>(rec, rec + 3), 1, 12, 10, *f, p);
        const double dx = 5.3 - 0.5, dy = 4.7 - 0.5;
        for (int y = 0; y < 10; ++y)
            for (int x = 0; x < 12; ++x) {
                const bool in = std::abs(x - dx) <= f->xwidth() && std::abs(y - dy) <= f->ywidth()
                                && std::abs(f->eval(x - dx, y - dy)) >= Film::kMinWeight * f->eval(0, 0);
                ASSERT_EQ(px(img, x, y, 0), in ? 1.0f : 0.0f) << name << " " << x << "," << y;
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
