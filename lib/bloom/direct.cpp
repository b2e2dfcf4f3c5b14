// direct: the glow by its definition, O(N d^2), the reference (bloom.h):
//   bloom(p) = sum_{q != p} f(|p-q|) S(q) / sum_{q != p} f(|p-q|),
// f pbrt's (1 - r/d)^4 over the disc.  And the few bright pixels whose
// share fft and fast sum the same way, scattered over their discs.
#include "bloom_pvt.h"

namespace hdrfilm::bloom_pvt {

void direct_at(const Source& s, double d, const KernelTable& K, int x, int y, double out[3],
               double& den)
{
    const int R = int(std::ceil(d));
    double n0 = 0, n1 = 0, n2 = 0, dn = 0;  // locals: out and den may alias
    for (int yy = std::max(0, y - R); yy <= std::min(s.h - 1, y + R); ++yy) {
        const int half = K.half(yy - y);
        const int x0 = std::max(-half, -x), x1 = std::min(half, s.w - 1 - x);
        const float* krow = K.row(yy - y);
        const float* r0 = &s.c[0][size_t(yy) * s.w + x];
        const float* r1 = &s.c[1][size_t(yy) * s.w + x];
        const float* r2 = &s.c[2][size_t(yy) * s.w + x];
        for (int dx = x0; dx <= x1; ++dx) {
            const double f = krow[dx];
            dn += f, n0 += f * r0[dx], n1 += f * r1[dx], n2 += f * r2[dx];
        }
    }
    out[0] = n0, out[1] = n1, out[2] = n2, den = dn;
}

void glow_direct(const Source& s, const BloomParams& p, double d, std::vector<float> g[3],
                 int nthreads)
{
    const KernelTable K(d, p.include_center, s.w, s.h);
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        for (int x = 0; x < s.w; ++x) {
            double num[3], den;
            direct_at(s, d, K, x, int(y), num, den);
            const size_t i = size_t(y) * s.w + x;
            for (int c = 0; c < 3; ++c)
                g[c][i] = den > 0 ? float(num[c] / den) : no_glow(s, p, c, i);
        }
    });
}

// The few brightest pixels, whose share of the glow is summed exactly:
// those above `times` the scene's level, within a budget of direct work
// (4e8 taps).  FFT round-off and a reduced resolution both err in
// proportion to the largest values: without the sun in them, they err in
// proportion to the rest of the scene.  The level is the mean magnitude of
// the pixels below 100x the mean (a sun can hold most of the mean itself).
Bright select_bright(const Source& s, double d, double times, int nthreads, BloomReport& report)
{
    const size_t npix = s.c[0].size();
    std::vector<float> mag(npix);  // not kept: fast's cells reuse its memory
    std::vector<double> rsum(s.h, 0.0), rlevel(s.h, 0.0);  // per row
    std::vector<size_t> rcount(s.h, 0);
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        for (size_t i = size_t(y) * s.w; i < size_t(y + 1) * s.w; ++i) {
            mag[i] = magnitude(s, i);
            rsum[y] += mag[i];
        }
    });
    double mean = 0;
    for (double v : rsum)
        mean += v;
    mean /= double(npix);
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        for (size_t i = size_t(y) * s.w; i < size_t(y + 1) * s.w; ++i)
            if (mag[i] <= 100 * mean)
                rlevel[y] += mag[i], ++rcount[y];
    });
    double level = 0;
    size_t nlevel = 0;
    for (int y = 0; y < s.h; ++y)
        level += rlevel[y], nlevel += rcount[y];
    level = nlevel ? level / double(nlevel) : mean;
    const size_t budget = size_t(std::max(0.0, 4e8 / (direct_cost(1, d) + 1)));
    Bright b;
    b.mask.assign(npix, 0);
    if (!(level > 0))
        return b;
    const double over = times * level;
    std::vector<std::vector<size_t>> rows(s.h);
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        for (size_t i = size_t(y) * s.w; i < size_t(y + 1) * s.w; ++i)
            if (mag[i] > over)
                rows[y].push_back(i);
    });
    std::vector<size_t> bright;
    for (const auto& r : rows)
        bright.insert(bright.end(), r.begin(), r.end());
    if (bright.size() > budget) {
        std::nth_element(bright.begin(), bright.begin() + budget, bright.end(),
                         [&](size_t a, size_t b) { return mag[a] > mag[b]; });
        bright.resize(budget);
    }
    for (size_t i : bright)
        b.mask[i] = 1;
    b.index = std::move(bright);
    report.splatted = int(b.index.size());
    return b;
}

std::vector<float> bright_values(const Source& s, const std::vector<size_t>& bright)
{
    std::vector<float> v(3 * bright.size());
    for (size_t j = 0; j < bright.size(); ++j)
        for (int c = 0; c < 3; ++c)
            v[3 * j + c] = s.c[c][bright[j]];
    return v;
}

namespace {

// Row y of add_bright.
void add_bright_row(int y, int w, const std::vector<size_t>& bright, const std::vector<float>& values,
                    int R, const KernelTable& K, std::vector<float> num[3])
{
    float* o0 = &num[0][size_t(y) * w];
    float* o1 = &num[1][size_t(y) * w];
    float* o2 = &num[2][size_t(y) * w];
    for (size_t j = 0; j < bright.size(); ++j) {
        const size_t q = bright[j];
        const int qx = int(q % w), qy = int(q / w);
        const int dy = y - qy;
        if (dy < -R || dy > R)
            continue;
        const int half = K.half(dy);
        const float* krow = K.row(dy) - qx;
        const float v0 = values[3 * j], v1 = values[3 * j + 1], v2 = values[3 * j + 2];
        add_row3(o0, o1, o2, krow, v0, v1, v2, std::max(0, qx - half), std::min(w - 1, qx + half));
    }
}

}  // namespace

// num[c][i] += f(|p_i - q|) S_c(q) over the bright pixels q: along each
// row, the chord of the disc.  In float, as the glow is kept: each term's
// round-off is relative to the sum it joins.
void add_bright(int w, int h, const std::vector<size_t>& bright, const std::vector<float>& values,
                double d, const KernelTable& K, std::vector<float> num[3], int nthreads)
{
    if (bright.empty())
        return;
    const int R = int(std::ceil(d));
    parallel_rows(0, h, nthreads,
                  [&](int64_t y) { add_bright_row(int(y), w, bright, values, R, K, num); });
}

}  // namespace hdrfilm::bloom_pvt
