// auto: direct where it is cheap, else fast if, at some 250 sampled pixels,
// twice its error against the definition is within the tolerance, else fft.
#include "bloom_pvt.h"

#include <utility>

namespace hdrfilm::bloom_pvt {

namespace {

using Points = std::vector<std::pair<int, int>>;

// The angle between the eight rays of check_points' rings: 0.785 rad, a
// little under pi/4 (kPi / 4 would move a quarter of the ring samples by a
// pixel).  The check was measured with these samples (bench_bloom
// --auto-check), so they stay as they are.
constexpr double kRingStep = 0.785;

// The centre of check_points' rings: the pixel of largest green, first in
// scan order.  A cheap stand-in for the brightest pixel, not magnitude():
// taking that instead moves the rings, and the checked error, on some
// scenes (night.exr, studio.exr, forest.exr).
size_t largest_green(const Source& s)
{
    size_t bi = 0;
    for (size_t i = 0; i < s.c[1].size(); ++i)
        if (s.c[1][i] > s.c[1][bi])
            bi = i;
    return bi;
}

// Where auto checks: a stratified 12x8 grid, the corners, rings around the
// brightest pixel (largest_green), and in each of 8x4 blocks the pixel of
// brightest glow (where an error relative to the glow weighs most against
// the mean) and the brightest pixel with its neighbours k and 2k away
// (where fast's near field errs most), both by magnitude().
Points check_points(const Source& s, double d, int k, const std::vector<float> g[3])
{
    Points pts;
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 12; ++i)
            pts.emplace_back(int((i + 0.5) * s.w / 12), int((j + 0.5) * s.h / 8));
    pts.emplace_back(0, 0), pts.emplace_back(s.w - 1, s.h - 1);
    pts.emplace_back(s.w - 1, 0), pts.emplace_back(0, s.h - 1);
    const size_t bi = largest_green(s);
    const int bx = int(bi % s.w), by = int(bi / s.w);
    for (int a = 0; a < 8; ++a)
        for (double rr : {1.0, 0.25 * d, 0.75 * d, 1.1 * d}) {
            int x = std::clamp(int(bx + rr * std::cos(a * kRingStep)), 0, s.w - 1);
            int y = std::clamp(int(by + rr * std::sin(a * kRingStep)), 0, s.h - 1);
            pts.emplace_back(x, y);
        }
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 8; ++i) {
            const int x0 = i * s.w / 8, x1 = (i + 1) * s.w / 8, y0 = j * s.h / 4, y1 = (j + 1) * s.h / 4;
            int best = -1, src = -1;
            float top = -1, srctop = -1;
            for (int y = y0; y < y1; ++y)
                for (int x = x0; x < x1; ++x) {
                    const size_t q = size_t(y) * s.w + x;
                    const float v = magnitude(g[0][q], g[1][q], g[2][q]);
                    const float u = magnitude(s, q);
                    if (v > top)
                        top = v, best = int(q);
                    if (u > srctop)
                        srctop = u, src = int(q);
                }
            if (best >= 0)
                pts.emplace_back(best % s.w, best / s.w);
            if (src >= 0)
                for (int o : {0, k, 2 * k})
                    pts.emplace_back(std::clamp(src % s.w + o, 0, s.w - 1), src / s.w);
        }
    std::sort(pts.begin(), pts.end());
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    return pts;
}

// Largest error of the result over sampled pixels, relative to the mean
// luminance: |glow - direct| times the weight, with which the glow enters.
double sampled_error(const Source& s, const BloomParams& p, double d, const std::vector<float> g[3],
                     const Points& pts)
{
    double meanY = 0;
    for (size_t i = 0; i < s.c[0].size(); ++i)
        meanY += std::abs(luminance(p.luma, s.c[0][i], s.c[1][i], s.c[2][i]));
    meanY /= double(s.c[0].size());
    if (!(meanY > 0))
        return 0;
    const KernelTable K(d, p.include_center, s.w, s.h);
    double worst = 0;
    for (auto [x, y] : pts) {
        double num[3], den;
        direct_at(s, d, K, x, y, num, den);
        const size_t i = size_t(y) * s.w + x;
        for (int c = 0; c < 3; ++c) {
            const double want = den > 0 ? num[c] / den : no_glow(s, p, c, i);
            worst = std::max(worst, p.weight * std::abs(g[c][i] - want) / meanY);
        }
    }
    return worst;
}

}  // namespace

void glow_auto(Source& s, const BloomParams& p, double d, std::vector<float> g[3], int nthreads,
               BloomReport& report, bool fft_allowed)
{
    if (d < 1 || direct_cost(double(s.w) * s.h, d) < 3e7) {
        report.used = BloomMethod::Direct;
        glow_direct(s, p, d, g, nthreads);
        return;
    }
    // fast, checked against the definition at sampled pixels, else fft.
    // The check samples some 250 pixels, so it must pass with a margin of
    // 2: on the eight held-in scenes the worst pixel erred 1.0-1.5x the
    // worst sampled one, 2.5x where both were a tenth of the tolerance
    // (bench_bloom --auto-check).
    const int k = fast_factor_for(d);
    if (k >= 2) {
        glow_fast(s, p, d, k, g, nthreads, report);
        report.checked_error = sampled_error(s, p, d, g, check_points(s, d, k, g));
        if (2 * report.checked_error <= p.tolerance) {
            report.used = BloomMethod::Fast;
            report.factor = k;
            return;
        }
        report.near = report.splatted = 0;
    }
    report.used = BloomMethod::FFT;
    if (!fft_allowed)
        return;
    for (int c = 0; c < 3; ++c)
        std::vector<float>().swap(g[c]);  // fft makes its own, from S
    glow_fft(s, p, d, g, nthreads, report);
}

}  // namespace hdrfilm::bloom_pvt
