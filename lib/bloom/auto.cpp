// auto: direct where it is cheap, else fast if, at some 250 sampled pixels,
// twice its error against the definition is within the tolerance, else fft.
#include "bloom_pvt.h"

#include <cstring>
#include <tuple>
#include <utility>

namespace hdrfilm::bloom_pvt {

namespace {

using Points = std::vector<std::pair<int, int>>;

// The angle between the eight rays of check_points' rings: 0.785 rad, a
// little under pi/4 (kPi / 4 would move a quarter of the ring samples by a
// pixel).  The check was measured with these samples (bench_bloom
// --auto-check), so they stay as they are.
constexpr double kRingStep = 0.785;

// What check_points and sampled_error need of every pixel, in one pass
// shared among the threads (each row on its own, then the rows in order,
// so the result is that of a scan in order): the centre of the rings, the
// pixel of largest green, first in scan order (a cheap stand-in for the
// brightest pixel, not magnitude(): taking that instead moves the rings,
// and the checked error, on some scenes: night.exr, studio.exr,
// forest.exr); in each of 8x4 blocks the pixel of brightest glow and the
// brightest pixel, both by magnitude() and first in scan order; and the
// mean luminance.
struct Scan {
    size_t green = 0;
    int glow[4][8], src[4][8];
    double meanY = 0;
};

Scan scan(const Source& s, const BloomParams& p, const std::vector<float> g[3], int nthreads)
{
    struct RowScan {
        int green = 0;
        float top[8], srctop[8];
        int best[8], src[8];
        double sumY = 0;
    };
    std::vector<RowScan> rows(s.h);
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        RowScan& r = rows[y];
        const size_t o = size_t(y) * s.w;
        const float* G = &s.c[1][o];
        for (int x = 1; x < s.w; ++x)
            if (G[x] > G[r.green])
                r.green = x;
        for (int i = 0; i < 8; ++i) {
            r.top[i] = r.srctop[i] = -1, r.best[i] = r.src[i] = -1;
            for (int x = i * s.w / 8; x < (i + 1) * s.w / 8; ++x) {
                const size_t q = o + x;
                const float v = magnitude(g[0][q], g[1][q], g[2][q]);
                const float u = magnitude(s, q);
                if (v > r.top[i])
                    r.top[i] = v, r.best[i] = x;
                if (u > r.srctop[i])
                    r.srctop[i] = u, r.src[i] = x;
            }
        }
        for (int x = 0; x < s.w; ++x)
            r.sumY += std::abs(luminance(p.luma, s.c[0][o + x], s.c[1][o + x], s.c[2][o + x]));
    });
    Scan sc;
    for (int y = 0; y < s.h; ++y) {
        if (s.c[1][size_t(y) * s.w + rows[y].green] > s.c[1][sc.green])
            sc.green = size_t(y) * s.w + rows[y].green;
        sc.meanY += rows[y].sumY;
    }
    sc.meanY /= double(s.c[0].size());
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 8; ++i) {
            float top = -1, srctop = -1;
            int best = -1, src = -1;
            for (int y = j * s.h / 4; y < (j + 1) * s.h / 4; ++y) {
                const RowScan& r = rows[y];
                if (r.best[i] >= 0 && r.top[i] > top)
                    top = r.top[i], best = y * s.w + r.best[i];
                if (r.src[i] >= 0 && r.srctop[i] > srctop)
                    srctop = r.srctop[i], src = y * s.w + r.src[i];
            }
            sc.glow[j][i] = best, sc.src[j][i] = src;
        }
    return sc;
}

// Where auto checks: a stratified 12x8 grid, the corners, rings around the
// pixel of largest green, and in each of 8x4 blocks the pixel of
// brightest glow (where an error relative to the glow weighs most against
// the mean) and the brightest pixel with its neighbours k and 2k away
// (where fast's near field errs most).
Points check_points(const Source& s, double d, int k, const Scan& sc)
{
    Points pts;
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 12; ++i)
            pts.emplace_back(int((i + 0.5) * s.w / 12), int((j + 0.5) * s.h / 8));
    pts.emplace_back(0, 0), pts.emplace_back(s.w - 1, s.h - 1);
    pts.emplace_back(s.w - 1, 0), pts.emplace_back(0, s.h - 1);
    const int bx = int(sc.green % s.w), by = int(sc.green / s.w);
    for (int a = 0; a < 8; ++a)
        for (double rr : {1.0, 0.25 * d, 0.75 * d, 1.1 * d}) {
            int x = std::clamp(int(bx + rr * std::cos(a * kRingStep)), 0, s.w - 1);
            int y = std::clamp(int(by + rr * std::sin(a * kRingStep)), 0, s.h - 1);
            pts.emplace_back(x, y);
        }
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 8; ++i) {
            const int best = sc.glow[j][i], src = sc.src[j][i];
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

// The definition's numerators at points of one row y (x = xs[0..n)), for
// the check: direct_at's sums, but the products and their sums in float,
// in 8 lanes of at most 8 terms, a block of 64 taps then added in double
// (within some 16 units of float rounding, 1e-6, of the sum of the terms'
// magnitudes whatever d, against errors of 1e-4 of the glow that the check
// looks for);
// no weight sum (the exact one is W's).  The points of a row together: a
// row of S is read once for all of them, while it is in cache (the check's
// points come in rows: the grid's, and each block's brightest pixel with
// its neighbours k and 2k away), and every point's sum is the same as alone.
void numerators_row(const Source& s, const KernelTable& K, int y, const std::vector<int>& xs,
                    std::vector<double>& out)
{
    // GCC's vector extension: eight float lanes, loaded unaligned by memcpy
    // (the compiler's own vectorisation of plain lanes shuffled them).
    using f8 = float __attribute__((vector_size(32)));
    out.assign(3 * xs.size(), 0.0);
    for (int yy = std::max(0, y - K.Ry); yy <= std::min(s.h - 1, y + K.Ry); ++yy) {
        const int half = K.half(yy - y);
        const float* kr = K.row(yy - y);
        for (size_t j = 0; j < xs.size(); ++j) {
            const int x = xs[j];
            const int x0 = std::max(-half, -x), x1 = std::min(half, s.w - 1 - x);
            const float* r[3] = {&s.c[0][size_t(yy) * s.w + x], &s.c[1][size_t(yy) * s.w + x],
                                 &s.c[2][size_t(yy) * s.w + x]};
            f8 f, v;
            int dx = x0;
            while (dx + 7 <= x1) {  // blocks of 64 taps, 8 a lane, then into double
                f8 a[3] = {};
                for (int i = 0; i < 8 && dx + 7 <= x1; ++i, dx += 8) {
                    std::memcpy(&f, kr + dx, sizeof f);
                    for (int c = 0; c < 3; ++c) {
                        std::memcpy(&v, r[c] + dx, sizeof v);
                        a[c] += f * v;
                    }
                }
                for (int c = 0; c < 3; ++c) {
                    float t = 0;
                    for (int l = 0; l < 8; ++l)
                        t += a[c][l];
                    out[3 * j + c] += t;
                }
            }
            float t[3] = {0, 0, 0};
            for (; dx <= x1; ++dx)
                for (int c = 0; c < 3; ++c)
                    t[c] += kr[dx] * r[c][dx];
            for (int c = 0; c < 3; ++c)
                out[3 * j + c] += t[c];
        }
    }
}

// Largest error of the result over sampled pixels, relative to the mean
// luminance: |glow - direct| times the weight, with which the glow enters.
// The rows of points shared among the threads.
double sampled_error(const Source& s, const BloomParams& p, double d, const std::vector<float> g[3],
                     const Points& pts, double meanY, int nthreads)
{
    if (!(meanY > 0) || pts.empty())
        return 0;
    const KernelTable K(d, p.include_center, s.w, s.h);
    const WeightSums W(K, s.w, s.h);
    std::vector<std::pair<int, std::vector<int>>> rows;  // y, its points' x
    {
        Points byrow = pts;
        std::sort(byrow.begin(), byrow.end(),
                  [](const auto& a, const auto& b) { return std::tie(a.second, a.first) < std::tie(b.second, b.first); });
        for (auto [x, y] : byrow) {
            if (rows.empty() || rows.back().first != y)
                rows.push_back({y, {}});
            rows.back().second.push_back(x);
        }
    }
    std::vector<double> err(rows.size(), 0.0);
    parallel_rows(0, int64_t(rows.size()), nthreads, [&](int64_t r) {
        const int y = rows[r].first;
        const std::vector<int>& xs = rows[r].second;
        std::vector<double> num;
        numerators_row(s, K, y, xs, num);
        for (size_t j = 0; j < xs.size(); ++j) {
            const double den = W.at(xs[j], y);
            const size_t i = size_t(y) * s.w + xs[j];
            for (int c = 0; c < 3; ++c) {
                const double want = den > 0 ? num[3 * j + c] / den : no_glow(s, p, c, i);
                err[r] = std::max(err[r], p.weight * std::abs(g[c][i] - want) / meanY);
            }
        }
    });
    return *std::max_element(err.begin(), err.end());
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
    const int k = fast_factor_for(d, p);
    if (k >= 2) {
        glow_fast(s, p, d, k, g, nthreads, report);
        const Scan sc = scan(s, p, g, nthreads);
        report.checked_error = sampled_error(s, p, d, g, check_points(s, d, k, sc), sc.meanY, nthreads);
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
        std::vector<float>().swap(g[c]);  // fft makes its own, from S (freed: fft reuses the memory)
    glow_fft(s, p, d, g, nthreads, report);
}

}  // namespace hdrfilm::bloom_pvt
