// Speed against error of hdrbloom's methods, against the direct sum.
//   bench_bloom IMAGE.exr [IMAGE2.exr ...]
//   bench_bloom --auto-check IMAGE...   (auto's check against its whole output)
//   bench_bloom --kernel D OUT.exr      (the kernel as an image, for oiiotool)
// For images over 1 Mpx the direct sum is evaluated on 4096 sampled pixels
// only (SAMPLES=N another number; the full sum takes minutes), and its time extrapolated from the
// previous image's measured direct time at the same radius, by N d^2.
//
// Each method is timed on the tool's path, bloom() in place on a frame with
// the blend, as hdrbloom runs it: cold (each run in a process of its own,
// `bench_bloom --once METHOD RADIUS FILE`: the file read as the tool reads
// it and one call, as a process's only frame), TOOL_RUNS times (default 3, 1
// over 4 Mpx), median and range, each run followed by one of the tool
// itself, `hdrbloom -v --method M --radius R FILE` (from this program's
// folder), its bloom stage; then the best of two warm runs (a stream's
// later frames, on the planes kept from the one before).  tool/cold is the
// ratio of the medians.  The errors are those of the glow alone
// (bloom_glow, untimed), auto's those of its output.
#include "hdrfilm/bloom.h"
#include "hdrfilm/imageio.h"

#include <OpenImageIO/timer.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace hdrfilm;

namespace {

// The definition at one pixel, plainly (the reference for sampled errors).
void direct_pixel(const OIIO::ImageBuf& img, double d, int x, int y, double out[3])
{
    const int w = img.spec().width, h = img.spec().height, R = int(std::ceil(d));
    double num[3] = {0, 0, 0}, den = 0;
    for (int qy = std::max(0, y - R); qy < std::min(h, y + R + 1); ++qy)
        for (int qx = std::max(0, x - R); qx < std::min(w, x + R + 1); ++qx) {
            if (qx == x && qy == y)
                continue;
            const double r = std::hypot(double(qx - x), double(qy - y));
            if (r >= d)
                continue;
            const double f = std::pow(1 - r / d, 4);
            const float* p = static_cast<const float*>(img.pixeladdr(qx, qy));
            den += f;
            for (int c = 0; c < 3; ++c)
                num[c] += f * p[c];
        }
    for (int c = 0; c < 3; ++c)
        out[c] = den > 0 ? num[c] / den : 0;
}

// An image as float, or a message on stderr.
bool load(const char* path, OIIO::ImageBuf& img)
{
    std::string err;
    if (!read_image(path, img, err)) {
        std::fprintf(stderr, "bench_bloom: %s: %s\n", path, err.c_str());
        return false;
    }
    img = img.copy(OIIO::TypeFloat);
    return true;
}

// The mean relative luminance: the unit of --tolerance.
double mean_luminance(const OIIO::ImageBuf& img)
{
    const int w = img.spec().width, h = img.spec().height;
    double sum = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float* q = static_cast<const float*>(img.pixeladdr(x, y));
            sum += std::abs(0.212671 * q[0] + 0.715160 * q[1] + 0.072169 * q[2]);
        }
    return sum / (double(w) * h);
}

// auto's sampled check against its whole output: for each image, auto as
// the tool runs it (R = 0.2) against the same blend by fft (exact to ~1e-7),
// the worst pixel's error less the output's own float rounding, both in the
// unit of --tolerance (the mean luminance).
int auto_check(int argc, char** argv)
{
    std::printf("%-16s %-6s %14s %14s %8s\n", "image", "chose", "checked", "worst pixel", "ratio");
    for (int a = 2; a < argc; ++a) {
        OIIO::ImageBuf img;
        if (!load(argv[a], img))
            return 1;
        BloomParams p;
        BloomReport rep;
        OIIO::ImageBuf out, ref;
        bloom(out, img, p, &rep);
        p.method = BloomMethod::FFT;
        bloom(ref, img, p);
        const int w = img.spec().width, h = img.spec().height;
        const double meanY = mean_luminance(img);
        double worst = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const float* o = static_cast<const float*>(out.pixeladdr(x, y));
                const float* r = static_cast<const float*>(ref.pixeladdr(x, y));
                for (int c = 0; c < 3; ++c)
                    worst = std::max(worst, std::abs(double(o[c]) - r[c])
                                                - 2 * std::abs(r[c]) * std::numeric_limits<float>::epsilon());
            }
        std::string name = argv[a];
        name = name.substr(name.find_last_of('/') + 1);
        std::printf("%-16s %-6s %14.3g %14.3g %8.2f\n", name.c_str(), name_of(kBloomMethods, rep.used),
                    rep.checked_error, worst / meanY,
                    rep.checked_error > 0 ? worst / meanY / rep.checked_error : 0.0);
    }
    return 0;
}

// The bloom stage of `hdrbloom -v --method M --radius R FILE > /dev/null`,
// in ms ("hdrbloom: bloom   123.4 ms"), from `bindir`: the median of `runs`
// cold runs, and their range; 0 if it did not run.
struct ToolTime {
    double median = 0, lo = 0, hi = 0;
};
ToolTime tool_stage(const std::string& bindir, const char* file, BloomMethod m, double radius, int runs)
{
    std::vector<double> t;
    for (int i = 0; i < runs; ++i) {
        const std::string cmd = "'" + bindir + "/hdrbloom' -v --method " + name_of(kBloomMethods, m)
                                + " --radius " + std::to_string(radius) + " '" + file
                                + "' 2>&1 >/dev/null";
        FILE* f = popen(cmd.c_str(), "r");
        if (!f)
            return {};
        char line[512];
        double ms = -1;
        while (std::fgets(line, sizeof line, f))
            if (std::sscanf(line, "hdrbloom: bloom %lf ms", &ms) == 1)
                break;
        while (std::fgets(line, sizeof line, f)) {
        }
        if (pclose(f) != 0 || ms < 0)
            return {};
        t.push_back(ms);
    }
    if (t.empty())
        return {};
    std::sort(t.begin(), t.end());
    return {t[t.size() / 2], t.front(), t.back()};
}

// bench_bloom --once in a new process: the milliseconds of its one call,
// or -1.
double once(const char* self, BloomMethod m, double radius, const char* file)
{
    const std::string cmd = "'" + std::string(self) + "' --once " + name_of(kBloomMethods, m) + " "
                            + std::to_string(radius) + " '" + file + "'";
    FILE* f = popen(cmd.c_str(), "r");
    if (!f)
        return -1;
    double ms = -1;
    if (std::fscanf(f, "%lf", &ms) != 1)
        ms = -1;
    return pclose(f) == 0 ? ms : -1;
}

}  // namespace

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_bloom IMAGE...\n       bench_bloom --kernel D OUT.exr\n"
                             "       bench_bloom --auto-check IMAGE...\n"
                             "       bench_bloom --once METHOD RADIUS IMAGE\n");
        return 2;
    }
    if (std::string(argv[1]) == "--auto-check")
        return auto_check(argc, argv);
    if (std::string(argv[1]) == "--once" && argc == 5) {
        // One cold call in a process of its own, as hdrbloom makes it: the
        // frame read, bloom() in place with the blend; its milliseconds.
        BloomParams p;
        if (!parse_name(kBloomMethods, argv[2], p.method)) {
            std::fprintf(stderr, "bench_bloom: --once: no method '%s'\n", argv[2]);
            return 2;
        }
        p.radius = std::atof(argv[3]);
        OIIO::ImageBuf img;
        std::string err;
        if (!read_image(argv[4], img, err)) {
            std::fprintf(stderr, "bench_bloom: %s: %s\n", argv[4], err.c_str());
            return 1;
        }
        OIIO::Timer t;
        if (!bloom(img, img, p, nullptr)) {
            std::fprintf(stderr, "bench_bloom: %s\n", img.geterror().c_str());
            return 1;
        }
        std::printf("%.3f\n", 1000 * t());
        return 0;
    }
    if (std::string(argv[1]) == "--kernel" && argc == 4) {
        // pbrt's kernel as an image, centre left out, normalised: for
        // oiiotool --convolve.
        const double d = std::atof(argv[2]);
        const int R = int(std::ceil(d)), n = 2 * R + 1;
        OIIO::ImageBuf k(OIIO::ImageSpec(n, n, 1, OIIO::TypeFloat));
        double sum = 0;
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                const double r = std::hypot(double(x - R), double(y - R));
                sum += (r > 0 && r < d) ? std::pow(1 - r / d, 4) : 0;
            }
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                const double r = std::hypot(double(x - R), double(y - R));
                *static_cast<float*>(k.pixeladdr(x, y))
                    = float(((r > 0 && r < d) ? std::pow(1 - r / d, 4) : 0) / sum);
            }
        std::string err;
        if (!write_image(k, argv[3], {}, err)) {
            std::fprintf(stderr, "bench_bloom: %s: %s\n", argv[3], err.c_str());
            return 1;
        }
        return 0;
    }
    std::string bindir = argv[0];
    bindir = bindir.find('/') == std::string::npos ? "." : bindir.substr(0, bindir.find_last_of('/'));
    std::printf("%-10s %6s %8s %-7s %16s %8s %16s %9s %12s %12s %12s %s\n", "image", "radius", "d px",
                "method", "cold ms", "warm ms", "tool ms", "tool/cold", "max rel err", "mean rel err",
                "max err/mY", "");
    double last_direct[2] = {0, 0}, last_cost[2] = {0, 0};  // per radius: s, N d^2
    for (int a = 1; a < argc; ++a) {
        OIIO::ImageBuf img;
        if (!load(argv[a], img))
            return 1;
        const int w = img.spec().width, h = img.spec().height;
        const bool sampled = double(w) * h > 1.1e6;
        const double meanY = mean_luminance(img);
        for (int ri = 0; ri < 2; ++ri) {
            const double radius = ri == 0 ? 0.05 : 0.2;
            BloomParams p;
            p.radius = radius;
            const double d = bloom_radius_px(p, w, h);
            // The reference: the full direct sum, or sampled pixels.
            std::vector<std::pair<int, int>> pts;
            OIIO::ImageBuf ref;
            double tref = 0;
            if (sampled) {
                std::mt19937 rng(7);
                const char* env_samples = std::getenv("SAMPLES");
                const int nsamples = env_samples ? std::max(1, std::atoi(env_samples)) : 4096;
                for (int i = 0; i < nsamples; ++i)
                    pts.emplace_back(int(rng() % w), int(rng() % h));
                tref = last_cost[ri] > 0 ? last_direct[ri] * double(w) * h * d * d / last_cost[ri] : 0;
            } else {
                OIIO::Timer t;
                bloom_glow(ref, img, p, BloomMethod::Direct);
                tref = t();
                last_direct[ri] = tref, last_cost[ri] = double(w) * h * d * d;
                for (int y = 0; y < h; ++y)
                    for (int x = 0; x < w; ++x)
                        pts.emplace_back(x, y);
            }
            std::vector<double> want(pts.size() * 3);
            for (size_t i = 0; i < pts.size(); ++i) {
                if (sampled) {
                    direct_pixel(img, d, pts[i].first, pts[i].second, &want[i * 3]);
                } else {
                    const float* q = static_cast<const float*>(ref.pixeladdr(pts[i].first, pts[i].second));
                    for (int c = 0; c < 3; ++c)
                        want[i * 3 + c] = q[c];
                }
            }
            std::printf("%4dx%-5d %6.2f %8.1f %-7s %16.0f %8s %16s %9s %12s %12s %12s %s\n", w, h, radius,
                        d, "direct", 1000 * tref, "", "", "", "0", "0", "0",
                        sampled ? "(glow alone; time estimated by N d^2; error on sampled pixels)"
                                : "(glow alone)");
            const char* env_runs = std::getenv("TOOL_RUNS");
            const int tool_runs = env_runs ? std::max(0, std::atoi(env_runs)) : (double(w) * h > 4.2e6 ? 1 : 3);
            for (BloomMethod m : {BloomMethod::FFT, BloomMethod::Fast, BloomMethod::Auto}) {
                // The tool's path: bloom() in place, blended.  Cold runs
                // (the planes bloom() keeps between frames given back: fresh
                // pages, as hdrbloom's only frame) alternating with the tool's
                // own runs, so that both meet the same load of this shared
                // host; then the best of two warm runs (a stream's later
                // frames).
                BloomParams pm = p;
                pm.method = m;
                OIIO::ImageBuf g;
                BloomReport rep;
                std::vector<double> colds, tools;
                double tm = 1e30;
                for (int run = 0; run < std::max(1, tool_runs) + 2; ++run) {
                    const bool cold = run < std::max(1, tool_runs);
                    if (cold) {
                        // In a process of its own (bench_bloom --once), as
                        // the tool's only frame: in this one, after other
                        // methods' runs, even bloom_release() and
                        // malloc_trim(0) left fast 1.25-1.94x quicker than
                        // the tool at 8K (docs/bloom.md).
                        const double ms = once(argv[0], m, radius, argv[a]);
                        if (ms >= 0)
                            colds.push_back(ms);
                    } else {
                        OIIO::ImageBuf frame = img.copy(OIIO::TypeFloat);
                        OIIO::Timer t;
                        bloom(frame, frame, pm, &rep);
                        tm = std::min(tm, t());
                        if (m == BloomMethod::Auto)
                            g = std::move(frame);  // its error is that of its output, below
                    }
                    if (cold && run < tool_runs) {
                        const ToolTime one = tool_stage(bindir, argv[a], m, radius, 1);
                        if (one.median > 0)
                            tools.push_back(one.median);
                    }
                }
                if (m != BloomMethod::Auto)  // the glow alone, for its error
                    bloom_glow(g, img, p, m, 0, &rep);
                std::sort(colds.begin(), colds.end());
                std::sort(tools.begin(), tools.end());
                if (colds.empty())
                    colds.push_back(0);  // --once failed: shown as 0
                const double cold = colds[colds.size() / 2];
                const double tool = tools.empty() ? 0 : tools[tools.size() / 2];
                char coldcol[64], toolcol[64] = "-";
                std::snprintf(coldcol, sizeof coldcol, colds.size() > 1 ? "%.0f (%.0f-%.0f)" : "%.0f",
                              cold, colds.front(), colds.back());
                if (!tools.empty())
                    std::snprintf(toolcol, sizeof toolcol, tools.size() > 1 ? "%.0f (%.0f-%.0f)" : "%.0f",
                                  tool, tools.front(), tools.back());
                double worst = 0, sum = 0, worst_abs = 0;
                for (size_t i = 0; i < pts.size(); ++i) {
                    const float* q = static_cast<const float*>(g.pixeladdr(pts[i].first, pts[i].second));
                    const float* in = static_cast<const float*>(img.pixeladdr(pts[i].first, pts[i].second));
                    for (int c = 0; c < 3; ++c) {
                        double ea = std::abs(q[c] - want[i * 3 + c]);
                        if (m == BloomMethod::Auto) {
                            // The output against the blend of the reference,
                            // less the output's own float rounding.
                            const double out = (1 - p.weight) * in[c] + p.weight * want[i * 3 + c];
                            ea = std::max(0.0, std::abs(q[c] - out)
                                                   - std::abs(out) * std::numeric_limits<float>::epsilon());
                        }
                        const double e = ea / std::max(std::abs(want[i * 3 + c]), 1e-20);
                        worst = std::max(worst, e), sum += e;
                        worst_abs = std::max(worst_abs, ea / meanY);
                    }
                }
                char note[160];
                note[0] = '\0';
                if (m == BloomMethod::Auto)
                    std::snprintf(note, sizeof note, "output: chose %s (checked %.2g)",
                                  name_of(kBloomMethods, rep.used), rep.checked_error);
                if (rep.factor > 1)
                    std::snprintf(note + std::strlen(note), sizeof note - std::strlen(note),
                                  " factor %d, %d bright, %d near", rep.factor, rep.splatted, rep.near);
                std::printf("%4dx%-5d %6.2f %8.1f %-7s %16s %8.1f %16s %9.2f %12.3g %12.3g %12.3g %s\n", w,
                            h, radius, d, name_of(kBloomMethods, m), coldcol, 1000 * tm, toolcol,
                            tool > 0 ? tool / cold : 0.0, worst, sum / (3 * pts.size()), worst_abs, note);
            }
        }
    }
    return 0;
}
