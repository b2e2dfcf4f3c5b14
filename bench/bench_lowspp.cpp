// hdrfilter at low sample counts (docs/samples.md, "Low sample counts"):
// negative-lobed filters against a known answer, --normalize stable
// against pbrt.  Three scenes on a 256 x 256 film, their samples covering
// the film's sample extent (as a renderer following --extent does):
//   gradient  L = 0.1 + 0.9 x / 256
//   checker   squares of 16 pixels, 0.1 and 1.0
//   sun       the gradient with a disc of radius 2 and L = 10^4 at (128.3, 128.7)
// The answer a pixel should converge to: the gradient at the pixel's centre
// (a linear function under a symmetric filter); for the sun, the gradient,
// at pixels whose footprint cannot reach the disc.  For the checker, the
// range of the scene over the pixel's footprint, [lo, hi] (its square's
// value inside a square, [0.1, 1] across an edge): the error is how far
// the pixel falls outside it, relative to the bound it passes, (lo - I) / lo
// or (I - hi) / hi -- a firefly or a hole, not the blur an edge gets (at an
// edge even gaussian is off its converged value by more than 50 % at 1 spp:
// which side the few samples fall on decides).
//   bench_lowspp kappa                   where kappa puts the line (treated pixels, errors)
//   bench_lowspp conditioning SCENE FILTER STREAM IMAGE   pixels over 0.5, and how many with sum w < kappa sum |w|
//   bench_lowspp imagetime [W H [MODE]]  image() at 4096 x 2048 (or W x H), 1 spp: stable against pbrt (or MODE alone)
//   bench_lowspp upsample                image mode beyond 2x up: treated pixels, pbrt's and stable's errors
//   bench_lowspp stream SCENE SPP random|jittered FILTER [SEED] > stream
//   bench_lowspp error SCENE FILTER IMAGE   median, 99.9th pct, max relative error, pixels > 0.5
#include "hdrfilm/film.h"

#include <OpenImageIO/imagebuf.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace hdrfilm;

static const int W = 256, H = 256;

static std::unique_ptr<Filter> make_filter(const std::string& name)
{
    FilterParams fp;
    fp.name = name;
    std::string err;
    auto f = Filter::create(fp, err);
    if (!f) {
        std::fprintf(stderr, "bench_lowspp: %s\n", err.c_str());
        std::exit(2);
    }
    return f;
}

static double gradient(double x) { return 0.1 + 0.9 * x / W; }
static int square(double v) { return int(std::floor(v / 16)) & 1; }
static bool in_sun(double x, double y) { return std::hypot(x - 128.3, y - 128.7) <= 2; }

static float radiance(const std::string& scene, double x, double y)
{
    if (scene == "checker")
        return square(x) == square(y) ? 1.0f : 0.1f;
    if (scene == "sun" && in_sun(x, y))
        return 1e4f;
    return float(gradient(x));
}

struct Reference {
    std::vector<double> lo, hi;  // lo < 0: not scored
};

static Reference reference(const std::string& scene, const Filter& f)
{
    Reference r;
    r.lo.assign(size_t(W) * H, -1), r.hi.assign(size_t(W) * H, -1);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            double v = gradient(i + 0.5);
            const double cx = i + 0.5, cy = j + 0.5, R = std::max(f.xwidth(), f.ywidth());
            if (scene == "checker") {
                const bool inside = int(std::floor((cx - R) / 16)) == int(std::floor((cx + R) / 16))
                                    && int(std::floor((cy - R) / 16)) == int(std::floor((cy + R) / 16));
                const double L = radiance(scene, cx, cy);
                r.lo[size_t(j) * W + i] = inside ? L : 0.1, r.hi[size_t(j) * W + i] = inside ? L : 1.0;
                continue;
            } else if (scene == "sun") {
                // The footprint is the square within the radius of the pixel's
                // centre: it misses the disc when farther than radius + 2.
                const double cheb = std::max(std::abs(i + 0.5 - 128.3), std::abs(j + 0.5 - 128.7));
                if (!(cheb - std::max(f.xwidth(), f.ywidth()) > 2 + 1e-9))
                    v = -1;
            }
            r.lo[size_t(j) * W + i] = r.hi[size_t(j) * W + i] = v;
        }
    return r;
}

// Records x y R G B (the value in each channel) over the film's sample extent.
static std::vector<float> samples(const std::string& scene, double spp, bool jittered, const Filter& f,
                                  unsigned seed)
{
    FilmParams p;
    p.xres = W, p.yres = H;
    Film film;
    std::string err;
    film.init(p, f, 3, -1, err);
    const SampleExtent e = film.sample_extent();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<float> rec;
    auto add = [&](float x, float y) {
        const float L = radiance(scene, x, y);
        rec.insert(rec.end(), {x, y, L, L, L});
    };
    if (jittered) {  // sqrt(spp) x sqrt(spp) strata per pixel
        const int k = std::max(1, int(std::lround(std::sqrt(spp))));
        for (int y = e.y0; y < e.y1; ++y)
            for (int x = e.x0; x < e.x1; ++x)
                for (int b = 0; b < k; ++b)
                    for (int a = 0; a < k; ++a)
                        add(x + (a + u(rng)) / k, y + (b + u(rng)) / k);
    } else {
        const size_t n = size_t(std::llround(spp * double(e.x1 - e.x0) * (e.y1 - e.y0)));
        for (size_t i = 0; i < n; ++i) {
            const float x = e.x0 + u(rng) * (e.x1 - e.x0), y = e.y0 + u(rng) * (e.y1 - e.y0);
            add(x, y);
        }
    }
    return rec;
}

struct Stats {
    double median = 0, p999 = 0, max = 0;
    int64_t over = 0;  // pixels with relative error > 0.5
};

static Stats error_of(const float* img, int stride, const Reference& ref)
{
    std::vector<double> e;
    Stats s;
    for (size_t i = 0; i < ref.lo.size(); ++i) {
        if (ref.lo[i] < 0)
            continue;
        const double v = img[i * stride];
        const double d = v < ref.lo[i] ? (ref.lo[i] - v) / ref.lo[i] : v > ref.hi[i] ? (v - ref.hi[i]) / ref.hi[i] : 0.0;
        e.push_back(std::isfinite(d) ? d : 1e30);
        s.over += e.back() > 0.5;
    }
    std::sort(e.begin(), e.end());
    s.median = e[e.size() / 2];
    s.p999 = e[std::min(e.size() - 1, size_t(0.999 * e.size()))];
    s.max = e.back();
    return s;
}

static OIIO::ImageBuf film_image(const std::vector<float>& rec, const Filter& f, FilmParams p,
                                 int64_t* treated)
{
    p.xres = W, p.yres = H;
    Film film;
    std::string err;
    film.init(p, f, 3, -1, err);
    film.add_samples(rec.data(), rec.size() / 5, 1);
    return film.image({"R", "G", "B"}, nullptr, treated);
}

// Where kappa puts the line: pixels it treats in the patterns that must
// stay pbrt's (jittered 4 and 16 spp, image-mode resampling by several
// factors), against the worst error it leaves at 1 and 2 random spp.
static int kappa_table()
{
    const double kappas[] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
    const char* filters[] = {"mitchell", "sinc", "lanczos"};
    const char* scored[] = {"gaussian", "mitchell", "sinc", "lanczos"};
    std::printf("pixels treated (of %d), by kappa; table 16\n", W * H);
    std::printf("%-34s", "pattern");
    for (double k : kappas)
        std::printf(" %7g", k);
    std::printf("\n");
    for (const char* fn : filters) {
        auto f = make_filter(fn);
        for (int spp : {4, 16}) {
            auto rec = samples("gradient", spp, true, *f, 7);
            std::printf("%-34s", (std::string(fn) + ", jittered " + std::to_string(spp) + " spp").c_str());
            for (double k : kappas) {
                FilmParams p;
                p.kappa = k;
                int64_t t = 0;
                film_image(rec, *f, p, &t);
                std::printf(" %7lld", (long long)t);
            }
            std::printf("\n");
        }
        // Image mode: a src x src image resampled to 256 x 256, each pixel a
        // sample at its centre.
        for (int src : {1024, 512, 384, 341, 256, 192, 171, 128, 100, 85, 64}) {
            std::vector<float> img(size_t(src) * src * 3);
            for (int j = 0; j < src; ++j)
                for (int i = 0; i < src; ++i)
                    for (int c = 0; c < 3; ++c)
                        img[(size_t(j) * src + i) * 3 + c] = float(gradient((i + 0.5) * W / src));
            std::printf("%-34s", (std::string(fn) + ", image " + std::to_string(src) + " -> 256").c_str());
            for (double k : kappas) {
                FilmParams p;
                p.kappa = k, p.xres = W, p.yres = H;
                Film film;
                std::string err;
                film.init(p, *f, 3, -1, err);
                film.add_image(img.data(), src, src, double(W) / src, double(H) / src, 1);
                int64_t t = 0;
                film.image({"R", "G", "B"}, nullptr, &t);
                std::printf(" %7lld", (long long)t);
            }
            std::printf("\n");
        }
    }
    std::printf("\nmax relative error (random positions; pbrt's division at the right)\n");
    std::printf("%-34s", "scene, filter, spp");
    for (double k : kappas)
        std::printf(" %7g", k);
    std::printf(" %7s\n", "pbrt");
    for (const char* scene : {"gradient", "checker", "sun"})
        for (const char* fn : scored) {
            auto f = make_filter(fn);
            const Reference ref = reference(scene, *f);
            for (int spp : {1, 2}) {
                auto rec = samples(scene, spp, false, *f, 11 + spp);
                std::printf("%-34s", (std::string(scene) + ", " + fn + ", " + std::to_string(spp)).c_str());
                for (double k : kappas) {
                    FilmParams p;
                    p.kappa = k;
                    OIIO::ImageBuf img = film_image(rec, *f, p, nullptr);
                    std::printf(" %7.3g", error_of(static_cast<const float*>(img.localpixels()), 3, ref).max);
                }
                FilmParams p;
                p.normalize = Normalize::Pbrt;
                OIIO::ImageBuf img = film_image(rec, *f, p, nullptr);
                std::printf(" %7.3g\n", error_of(static_cast<const float*>(img.localpixels()), 3, ref).max);
            }
        }
    return 0;
}

// Image mode beyond 2x up: a src x src gradient image resampled to 256 x
// 256 (each pixel a sample at its centre); pixels treated, and the worst
// relative error against the gradient at the pixel's centre, pbrt's and
// stable's, over the pixels whose footprint lies inside the image's
// samples (a margin of the radius plus one input pixel).
static int upsample_table()
{
    std::printf("image mode, strong upsampling to 256 x 256 (table 16): treated pixels, max relative error "
                "pbrt / stable\n");
    for (const char* fn : {"mitchell", "sinc", "lanczos"}) {
        auto f = make_filter(fn);
        for (int src : {128, 100, 85, 64, 32}) {
            std::vector<float> img(size_t(src) * src * 3);
            for (int j = 0; j < src; ++j)
                for (int i = 0; i < src; ++i)
                    for (int c = 0; c < 3; ++c)
                        img[(size_t(j) * src + i) * 3 + c] = float(gradient((i + 0.5) * W / src));
            double worst[2] = {0, 0};
            int64_t treated = 0;
            for (int m = 0; m < 2; ++m) {
                FilmParams p;
                p.xres = W, p.yres = H;
                p.normalize = m ? Normalize::Pbrt : Normalize::Stable;
                Film film;
                std::string err;
                film.init(p, *f, 3, -1, err);
                film.add_image(img.data(), src, src, double(W) / src, double(H) / src, 1);
                OIIO::ImageBuf out = film.image({"R", "G", "B"}, nullptr, m ? nullptr : &treated);
                const float* px = static_cast<const float*>(out.localpixels());
                const int margin = int(std::ceil(f->xwidth() + double(W) / src));
                for (int y = margin; y < H - margin; ++y)
                    for (int x = margin; x < W - margin; ++x) {
                        // The resampled gradient converges to the input's
                        // linear interpolation: the gradient itself.
                        const double want = gradient(x + 0.5);
                        const double e = std::abs(px[(size_t(y) * W + x) * 3] - want) / want;
                        worst[m] = std::max(worst[m], std::isfinite(e) ? e : 1e30);
                    }
            }
            std::printf("  %-9s %4d -> 256 (%.2fx up): treated %6lld, max error pbrt %-9.3g stable %.3g\n", fn,
                        src, double(W) / src, (long long)treated, worst[1], worst[0]);
        }
    }
    return 0;
}

// The film's image() alone at 4096 x 2048, 1 random sample a pixel (the
// values of gen_samples), mitchell, table 16, 2 threads: stable and pbrt,
// best of 5 -- what stable adds to making the image where it treats most.
static int imagetime(int w, int h, const std::string& only)
{
    auto f = make_filter("mitchell");
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<float> rec;
    const size_t n = size_t(w) * h;
    rec.reserve(n * 5);
    for (size_t i = 0; i < n; ++i) {
        const float x = u(rng) * w, y = u(rng) * h;
        rec.insert(rec.end(), {x, y, 1 + std::sin(x * 0.05f) * std::cos(y * 0.03f),
                               1 + std::sin(x * 0.11f + y * 0.07f), u(rng) * 0.1f + 0.5f});
    }
    for (Normalize norm : {Normalize::Pbrt, Normalize::Stable}) {
        if (!only.empty() && only != (norm == Normalize::Pbrt ? "pbrt" : "stable"))
            continue;
        FilmParams p;
        p.xres = w, p.yres = h, p.normalize = norm;
        Film film;
        std::string err;
        film.init(p, *f, 3, -1, err);
        film.add_samples(rec.data(), n, 2);
        // Wall time, and the process's CPU time over the call (both
        // threads': on a shared host the CPU time is the steadier figure).
        double best = 1e30, best_cpu = 1e30;
        int64_t treated = 0;
        for (int r = 0; r < 5; ++r) {
            const auto t0 = std::chrono::steady_clock::now();
            const std::clock_t c0 = std::clock();
            OIIO::ImageBuf img = film.image({"R", "G", "B"}, nullptr, &treated, 2);
            best_cpu = std::min(best_cpu, double(std::clock() - c0) / CLOCKS_PER_SEC);
            best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        std::printf("image() %dx%d, 1 spp, %-6s best of 5: %6.1f ms, CPU %6.1f ms, %lld pixels treated\n", w,
                    h, norm == Normalize::Pbrt ? "pbrt" : "stable", best * 1e3, best_cpu * 1e3,
                    (long long)treated);
    }
    return 0;
}

// Of the pixels of IMAGE (made from STREAM, a stream of this program) more
// than 0.5 off, how many are ill-conditioned by the issue's measure, sum w
// below kappa sum |w| (computed here from the stream's records, exact
// weights): the pixels a rule that leaves the others to pbrt can change.
static int conditioning(const std::string& scene, const std::string& fname, const char* stream, const char* image)
{
    auto f = make_filter(fname);
    FILE* in = std::fopen(stream, "rb");
    if (!in) {
        std::fprintf(stderr, "bench_lowspp: %s: cannot open\n", stream);
        return 1;
    }
    char line[256];
    while (std::fgets(line, sizeof line, in) && std::strcmp(line, "end\n") != 0) {
    }
    std::vector<float> rec(5);
    std::vector<double> sw(size_t(W) * H, 0.0), sa(size_t(W) * H, 0.0);
    while (std::fread(rec.data(), sizeof(float), 5, in) == 5) {
        const double dx = rec[0] - 0.5, dy = rec[1] - 0.5;
        for (int y = int(std::ceil(dy - f->ywidth())); y <= int(std::floor(dy + f->ywidth())); ++y)
            for (int x = int(std::ceil(dx - f->xwidth())); x <= int(std::floor(dx + f->xwidth())); ++x) {
                if (x < 0 || y < 0 || x >= W || y >= H)
                    continue;
                const double w = f->fx(x - dx) * f->fy(y - dy);
                sw[size_t(y) * W + x] += w, sa[size_t(y) * W + x] += std::abs(w);
            }
    }
    std::fclose(in);
    OIIO::ImageBuf img(image);
    if (!img.read(0, 0, true, OIIO::TypeFloat) || img.spec().width != W || img.spec().height != H) {
        std::fprintf(stderr, "bench_lowspp: %s: not a %dx%d image\n", image, W, H);
        return 1;
    }
    const float* px = static_cast<const float*>(img.localpixels());
    const Reference ref = reference(scene, *f);
    const double kappa = FilmParams().kappa;
    int64_t over = 0, ill = 0;
    for (size_t i = 0; i < ref.lo.size(); ++i) {
        if (ref.lo[i] < 0)
            continue;
        const double v = px[i * img.nchannels()];
        const double d = v < ref.lo[i] ? (ref.lo[i] - v) / ref.lo[i] : v > ref.hi[i] ? (v - ref.hi[i]) / ref.hi[i] : 0.0;
        if (d > 0.5) {
            ++over;
            ill += !(sw[i] >= kappa * sa[i]);
        }
    }
    std::printf("%lld pixels over 0.5, %lld of them with sum w < %g sum |w|\n", (long long)over, (long long)ill,
                kappa);
    return 0;
}

int main(int argc, char** argv)
{
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "kappa")
        return kappa_table();
    if (cmd == "upsample")
        return upsample_table();
    if (cmd == "imagetime")  // (for a profiler: imagetime W H [pbrt|stable], a smaller film, one mode)
        return imagetime(argc > 3 ? std::atoi(argv[2]) : 4096, argc > 3 ? std::atoi(argv[3]) : 2048,
                         argc > 4 ? argv[4] : "");
    if (cmd == "conditioning" && argc == 6)
        return conditioning(argv[2], argv[3], argv[4], argv[5]);
    if (cmd == "stream" && argc >= 6) {
        auto f = make_filter(argv[5]);
        auto rec = samples(argv[2], std::atof(argv[3]), !std::strcmp(argv[4], "jittered"), *f,
                           argc > 6 ? unsigned(std::atoi(argv[6])) : 1);
        std::printf("HDRSAMPLES 1\nresolution %d %d\nchannels R G B\nformat binary\nsamples %zu\nend\n", W,
                    H, rec.size() / 5);
        std::fwrite(rec.data(), sizeof(float), rec.size(), stdout);  // little-endian on x86 and ARM
        return std::fflush(stdout) == 0 ? 0 : 1;
    }
    if (cmd == "error" && argc == 5) {
        auto f = make_filter(argv[3]);
        OIIO::ImageBuf img(argv[4]);
        if (!img.read(0, 0, true, OIIO::TypeFloat) || img.spec().width != W || img.spec().height != H) {
            std::fprintf(stderr, "bench_lowspp: %s: not a %dx%d image\n", argv[4], W, H);
            return 1;
        }
        const Stats s = error_of(static_cast<const float*>(img.localpixels()), img.nchannels(),
                                 reference(argv[2], *f));
        std::printf("%.2g %.2g %.3g %lld\n", s.median, s.p999, s.max, (long long)s.over);
        return 0;
    }
    std::fprintf(stderr, "usage: bench_lowspp kappa | upsample | imagetime | conditioning SCENE FILTER STREAM IMAGE | stream SCENE SPP random|jittered FILTER [SEED] | "
                         "error SCENE FILTER IMAGE\n");
    return 2;
}
