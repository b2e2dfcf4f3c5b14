// Speed against error of hdrbloom's methods, against the direct sum.
//   bench_bloom IMAGE.exr [IMAGE2.exr ...]
//   bench_bloom --auto-check IMAGE...   (auto's check against its whole output)
//   bench_bloom --kernel D OUT.exr      (the kernel as an image, for oiiotool)
// For images over 1 Mpx the direct sum is evaluated on 4096 sampled pixels
// only (the full sum takes minutes), and its time extrapolated from the
// previous image's measured direct time at the same radius, by N d^2.
#include "hdrfilm/bloom.h"
#include "hdrfilm/imageio.h"

#include <OpenImageIO/timer.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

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

}  // namespace

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_bloom IMAGE...\n       bench_bloom --kernel D OUT.exr\n"
                             "       bench_bloom --auto-check IMAGE...\n");
        return 2;
    }
    if (std::string(argv[1]) == "--auto-check")
        return auto_check(argc, argv);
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
    std::printf("%-10s %6s %8s %-7s %10s %8s %12s %12s %12s %s\n", "image", "radius", "d px", "method",
                "cold ms", "warm ms", "max rel err", "mean rel err", "max err/mY", "");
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
                for (int i = 0; i < 4096; ++i)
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
            std::printf("%4dx%-5d %6.2f %8.1f %-7s %10.0f %8s %12s %12s %12s %s\n", w, h, radius, d,
                        "direct", 1000 * tref, "", "0", "0", "0", sampled ? "(time estimated by N d^2; error on 4096 sampled pixels)" : "");
            for (BloomMethod m : {BloomMethod::FFT, BloomMethod::Fast, BloomMethod::Auto}) {
                // The first run is the tool's (hdrbloom runs once, cold: its
                // buffers fresh pages, its caches empty); then the best of
                // two more (warm: the allocator gives back the pages just
                // freed).  The host is shared and noisy.
                OIIO::ImageBuf g;
                BloomReport rep;
                double tm = 1e30, cold = 0;
                for (int run = 0; run < 3; ++run) {
                    OIIO::ImageBuf fresh;
                    OIIO::Timer t;
                    if (m == BloomMethod::Auto) {
                        // Auto as the tool runs it, the blend included; its
                        // error is measured on that output, below.
                        bloom(fresh, img, p, &rep);
                    } else {
                        bloom_glow(fresh, img, p, m, 0, &rep);
                    }
                    const double s = t();
                    if (run == 0)
                        cold = s;
                    else
                        tm = std::min(tm, s);
                    g = std::move(fresh);
                }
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
                std::printf("%4dx%-5d %6.2f %8.1f %-7s %10.1f %8.1f %12.3g %12.3g %12.3g %s\n", w, h,
                            radius, d, name_of(kBloomMethods, m), 1000 * cold, 1000 * tm, worst,
                            sum / (3 * pts.size()), worst_abs, note);
            }
        }
    }
    return 0;
}
