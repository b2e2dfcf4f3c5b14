// Speed against error of hdrfilter's film: samples per second for each
// filter, table 16 against exact evaluation, 1 and 2 threads, on 10^7
// random samples into a 1920x1080 film; and the error of each table size
// against exact evaluation beside its speed; and the cost of the default
// --normalize stable against pbrt's plain division, side by side in one
// run (both accumulate pbrt's sums alone: stable differs only in how the
// image is made from them, which this table does not time).
//
// Each figure times the tool's own path: the records are written once as
// a binary sample stream to a file, and every run reads that file with
// hdrfilter's reader and adds it to the film as hdrfilter's frame stage
// does (add_frame: its batches, binning and splat), so that the figure is
// the samples stage `hdrfilter -v` reports less the process's start-up
// and the image's output.
//   bench_film [NSAMPLES]
#include "hdrfilm/film.h"
#include "hdrfilm/samples.h"

#include <OpenImageIO/timer.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <random>
#include <unistd.h>
#include <vector>

using namespace hdrfilm;

static const int W = 1920, H = 1080;
// The stable-against-pbrt table's threads (BENCH_THREADS, default 2).
static const int kThreads = std::getenv("BENCH_THREADS") ? std::max(1, std::atoi(std::getenv("BENCH_THREADS"))) : 2;
static std::string g_stream;  // the binary sample stream, written once

static double run(const std::vector<float>&, size_t, const Filter& f, int table, int threads,
                  OIIO::ImageBuf* out = nullptr, Normalize norm = Normalize::Stable)
{
    FilmParams p;
    p.xres = W, p.yres = H, p.table = table;
    p.normalize = norm;
    p.keep_negative = true;
    Film film;
    std::string err;
    film.init(p, f, 3, -1, err);
    OIIO::Timer t;  // from opening the stream, as hdrfilter's stage
    const int fd = ::open(g_stream.c_str(), O_RDONLY);
    SampleReader reader;
    if (fd < 0 || !reader.open(fd, "", err) || !add_frame(reader, film, threads, err)) {
        std::fprintf(stderr, "bench_film: %s: %s\n", g_stream.c_str(), err.c_str());
        std::exit(1);
    }
    ::close(fd);
    const double s = t();
    if (out)
        *out = film.image({"R", "G", "B"});
    return s;
}

int main(int argc, char** argv)
{
    const size_t n = argc > 1 ? size_t(std::atof(argv[1])) : 10000000;
    std::vector<float> rec(n * 5);
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(0, 1);
    for (size_t i = 0; i < n; ++i) {
        float x = u(rng) * W, y = u(rng) * H;
        rec[i * 5] = x, rec[i * 5 + 1] = y;
        // A smooth scene with some detail: values 0..2.
        rec[i * 5 + 2] = 1 + std::sin(x * 0.05f) * std::cos(y * 0.03f);
        rec[i * 5 + 3] = 1 + std::sin(x * 0.11f + y * 0.07f);
        rec[i * 5 + 4] = u(rng) * 0.1f + 0.5f;
    }
    // The stream hdrfilter would read (gen_samples' format).
    char path[] = "/tmp/bench_film-XXXXXX";
    const int fd = mkstemp(path);
    FILE* out = fd >= 0 ? fdopen(fd, "wb") : nullptr;
    SampleHeader h;
    h.width = W, h.height = H, h.channels = {"R", "G", "B"}, h.binary = true, h.samples = int64_t(n);
    const std::string head = sample_header(h);
    if (!out || std::fwrite(head.data(), 1, head.size(), out) != head.size()
        || std::fwrite(rec.data(), sizeof(float), rec.size(), out) != rec.size() || std::fclose(out) != 0) {
        std::fprintf(stderr, "bench_film: cannot write %s\n", path);
        return 1;
    }
    g_stream = path;
    struct Unlink {
        ~Unlink() { ::unlink(g_stream.c_str()); }
    } unlink_at_exit;
    std::printf("film %dx%d, %.3g random samples of 3 channels (%.1f per pixel), read from a binary stream\n"
                "as hdrfilter's samples stage reads and adds them (add_frame)\n", W, H, double(n),
                double(n) / (W * H));
    std::printf("%-10s %-8s %14s %14s\n", "filter", "mode", "1 thread M/s", "2 threads M/s");
    for (const char* name : {"box", "triangle", "gaussian", "mitchell", "sinc", "lanczos"}) {
        FilterParams fp;
        fp.name = name;
        std::string err;
        auto f = Filter::create(fp, err);
        for (int table : {16, 0}) {
            double t1 = run(rec, n, *f, table, 1), t2 = run(rec, n, *f, table, 2);
            std::printf("%-10s %-8s %14.1f %14.1f\n", name, table ? "table16" : "exact",
                        n / t1 / 1e6, n / t2 / 1e6);
        }
    }
    // Stable against pbrt, alternated (the machine is shared): RUNS pairs,
    // the median of the ratios.
    std::printf("\n--normalize stable against pbrt (table 16, %d thread%s, BENCH_THREADS; 5 alternating pairs, median)\n",
                kThreads, kThreads == 1 ? "" : "s");
    std::printf("%-10s %12s %12s %12s %14s\n", "filter", "pbrt M/s", "stable M/s", "ratio", "film B/pixel");
    for (const char* name : {"box", "mitchell", "sinc", "lanczos"}) {
        FilterParams fp;
        fp.name = name;
        std::string err;
        auto f = Filter::create(fp, err);
        std::vector<double> tp, ts, ratio;
        for (int k = 0; k < 5; ++k) {
            tp.push_back(run(rec, n, *f, 16, kThreads, nullptr, Normalize::Pbrt));
            ts.push_back(run(rec, n, *f, 16, kThreads, nullptr, Normalize::Stable));
            ratio.push_back(tp.back() / ts.back());
        }
        auto median = [](std::vector<double> v) {
            std::sort(v.begin(), v.end());
            return v[v.size() / 2];
        };
        // (The film's bytes a pixel: pbrt's sums in both modes.)
        std::printf("%-10s %12.1f %12.1f %12.3f %14.0f\n", name, n / median(tp) / 1e6,
                    n / median(ts) / 1e6, median(ratio), Film::bytes_per_pixel(3));
    }
    std::printf("\ntable size against exact evaluation (mitchell; pixel error relative to the mean)\n");
    std::printf("%-8s %12s %12s %14s\n", "table", "max err", "RMS err", "2 threads M/s");
    FilterParams fp;
    fp.name = "mitchell";
    std::string err;
    auto f = Filter::create(fp, err);
    OIIO::ImageBuf exact;
    const double te = run(rec, n, *f, 0, 2, &exact);
    double mean = 0;
    const float* e = static_cast<const float*>(exact.localpixels());
    for (size_t i = 0; i < size_t(W) * H * 3; ++i)
        mean += std::abs(e[i]);
    mean /= double(W) * H * 3;
    for (int table : {4, 8, 16, 32, 64}) {
        OIIO::ImageBuf img;
        const double t = run(rec, n, *f, table, 2, &img);
        const float* a = static_cast<const float*>(img.localpixels());
        double worst = 0, sum2 = 0;
        for (size_t i = 0; i < size_t(W) * H * 3; ++i) {
            const double d = std::abs(a[i] - e[i]);
            worst = std::max(worst, d), sum2 += d * d;
        }
        std::printf("%-8d %12.3g %12.3g %14.1f\n", table, worst / mean,
                    std::sqrt(sum2 / (double(W) * H * 3)) / mean, n / t / 1e6);
    }
    std::printf("%-8s %12s %12s %14.1f\n", "exact", "0", "0", n / te / 1e6);
    return 0;
}
