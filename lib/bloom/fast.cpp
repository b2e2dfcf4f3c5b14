// fast: the sums at a resolution reduced by k.  Each pixel is splatted onto
// the 4 x 4 cells about it with Keys' weights (the transpose of Keys'
// interpolation), the cells are convolved with the kernel sampled at cell
// offsets (by FFT), and Keys' interpolation brings the sums back.  So the
// weight pixel q gives pixel p is K~(p, q) = sum over cell pairs a, b of
// w_a(p) w_b(q) Kl(a - b): twice-interpolated kernel samples, within
// O((k/d)^3) of K(p - q) where the kernel is smooth.  Corrected exactly:
//  - each pixel's own share K~(p, p) (it depends only on the pixel's place
//    in its cell);
//  - the near field: the kernel's cusp at r = 0 ((1 - r/d)^4 = 1 - 4r/d + ...)
//    is not smooth, and within a cell or two of q, K~ misses it by up to
//    ~0.5 k/d.  That matters only beside pixels much brighter than the
//    glow around them: for those q, K - K~ is added over the pixels within
//    2k of q;
//  - the bright pixels (100x the scene's level) are summed exactly over
//    the disc.
// Splat and interpolation are separable: 12 multiply-adds a pixel each for
// the three planes of S.  The weight sums are exact, as in fft.
//
// The stages, in order: select_bright (direct.cpp), splat, convolve_cells,
// own_shares, add_bright (direct.cpp), near_sources, add_near_field,
// interpolate.
#include "bloom_pvt.h"

#include "hdrfilm/maths.h"

#include <array>
#include <utility>

namespace hdrfilm::bloom_pvt {

// The reduction factor for fast, from d and the tolerance: the kernel's
// radius spans at least D = 48 sqrt((1e-3 / tolerance) (weight / 0.2))
// cells, so that fast's error stays the same fraction of the glow at every
// size (it depends on k / d, not on the image).  Its error, relative to the
// mean luminance in the blended output, falls as (k/d)^2 to (k/d)^2.7
// (measured on interior.exr and courtyard.exr at 1024x512 to 8192x4096,
// R = 0.05 and 0.2, against fft: docs/bloom.md); at d/k = 34 it reached
// 8.3e-4 (courtyard.exr, 1024x512, R = 0.2) and 1.1e-3 (interior.exr at
// 8192x4096, R = 0.05: over the tolerance, so auto's check sent it to
// fft), at d/k = 51 3.1e-4 and 2.2e-4 (sampled), within auto's margin of 2.  The error is proportional to the weight, and D to the root
// of its inverse, (k/d)^2 being the slowest fall seen.  And k <= 6, for the
// cost alone (a smaller k only lowers the error): each near-field source
// costs (4k + 1)^2 taps while the cells' FFT shrinks as 1/k^2, and at
// 2048x1024 k = 4 took 199 ms against 232 ms for k = 6.  Below d = 2D the
// factor is 1: fast is fft.
int fast_factor_for(double d, const BloomParams& p)
{
    const double D = 48 * std::sqrt((1e-3 / p.tolerance) * (std::max(p.weight, 1e-6) / 0.2));
    return int(std::clamp(std::floor(d / D), 1.0, 6.0));
}

namespace {

// Keys' cubic convolution weights (a = -1/2, Catmull-Rom) for the four
// cells X-1 .. X+2 about a point at X + t: they sum to 1 and reproduce
// quadratics, so interpolating with them errs O(k^3) on a smooth function.
inline void keys_weights(double t, double w[4])
{
    const double t2 = t * t, t3 = t2 * t;
    w[0] = -0.5 * t3 + t2 - 0.5 * t;
    w[1] = 1.5 * t3 - 2.5 * t2 + 1;
    w[2] = -1.5 * t3 + 2 * t2 + 0.5 * t;
    w[3] = 0.5 * t3 - 0.5 * t2;
}

// One axis of fast's cell grid: cells of k pixels, centre of cell X at
// pixel (X - 2 + 0.5) k - 0.5 (a margin of two cells each side), and for
// each pixel the first of its four cells and their weights.
struct CellAxis {
    int n = 0;
    std::vector<int> first;
    std::vector<std::array<double, 4>> w;
    CellAxis(int len, int k) : n((len + k - 1) / k + 4), first(len), w(len)
    {
        for (int x = 0; x < len; ++x)
            place(x, k, first[x], w[x]);
    }
    /// The same for any pixel coordinate, inside the image or not.
    static void place(int x, int k, int& first, std::array<double, 4>& w)
    {
        const double f = (x + 0.5) / k - 0.5 + 2;
        const int X = int(std::floor(f));
        first = X - 1;
        keys_weights(f - X, w.data());
    }
    /// The pixels whose cells include X: [lo, hi).
    std::pair<int, int> pixels_of(int X) const
    {
        auto lo = std::partition_point(first.begin(), first.end(), [X](int f) { return f + 3 < X; });
        auto hi = std::partition_point(first.begin(), first.end(), [X](int f) { return f <= X; });
        return {int(lo - first.begin()), int(hi - first.begin())};
    }
    /// The cell nearest pixel x: the larger of the two middle weights.
    int nearest(int x) const { return first[x] + 1 + (w[x][2] > w[x][1]); }
};

// Cross-correlation of two pixels' cell weights on one axis, c[D + 3] =
// sum over a - b = D of wp[a] wq[b], D in -3..3.
inline void cross_weights(const std::array<double, 4>& wp, const std::array<double, 4>& wq,
                          double c[7])
{
    for (int D = 0; D < 7; ++D)
        c[D] = 0;
    for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b)
            c[a - b + 3] += wp[a] * wq[b];
}

// fast's grid: cells of k pixels on both axes, and the kernel at cell
// offsets, Kl(D) = f(k |D|), tabulated as far as the grid reaches (d may
// exceed the image), by its formula beyond.
class Cells {
public:
    Cells(int w, int h, int k, double d)
        : k(k), ax(w, k), ay(h, k), nx(ax.n), ny(ay.n), Rx(std::min(int(std::ceil(d / k)), nx - 1)),
          Ry(std::min(int(std::ceil(d / k)), ny - 1)), m_d(d), m_tx(2 * Rx + 1),
          m_Kl(size_t(m_tx) * (2 * Ry + 1))
    {
        for (int dy = -Ry; dy <= Ry; ++dy)
            for (int dx = -Rx; dx <= Rx; ++dx)
                m_Kl[size_t(dy + Ry) * m_tx + dx + Rx] = formula(dx, dy);
    }

    const int k;
    const CellAxis ax, ay;
    const int nx, ny;  ///< cells on each axis
    const int Rx, Ry;  ///< the reach of the table

    /// Kl at cell offset (dx, dy).
    double kernel_at(int dx, int dy) const
    {
        return (std::abs(dx) > Rx || std::abs(dy) > Ry) ? formula(dx, dy)
                                                        : m_Kl[size_t(dy + Ry) * m_tx + dx + Rx];
    }

    /// K~ between pixels p and q, anywhere (the weights hold outside the
    /// image too): sum over cell offsets of the axes' weight correlations
    /// times Kl.
    double ktilde(int px, int py, int qx, int qy) const
    {
        int fpx, fpy, fqx, fqy;
        std::array<double, 4> wpx, wpy, wqx, wqy;
        CellAxis::place(px, k, fpx, wpx), CellAxis::place(py, k, fpy, wpy);
        CellAxis::place(qx, k, fqx, wqx), CellAxis::place(qy, k, fqy, wqy);
        double cx[7], cy[7], kt = 0;
        cross_weights(wpx, wqx, cx), cross_weights(wpy, wqy, cy);
        const int D0x = fpx - fqx, D0y = fpy - fqy;
        for (int Dy = -3; Dy <= 3; ++Dy)
            for (int Dx = -3; Dx <= 3; ++Dx)
                kt += cx[Dx + 3] * cy[Dy + 3] * kernel_at(D0x + Dx, D0y + Dy);
        return kt;
    }

private:
    double formula(int dx, int dy) const
    {
        return kernel(k * std::sqrt(double(dx) * dx + double(dy) * dy), m_d);
    }
    double m_d;
    int m_tx;
    std::vector<double> m_Kl;
};

// Splat, the transpose of Keys' interpolation: L_c(X, Y) = sum over q of
// w_X(qx) w_Y(qy) S_c(q), the bright pixels left out (they are summed
// exactly).  Rows onto cell columns, then those onto cell rows.
std::vector<std::vector<double>> splat(const Source& s, const Cells& C,
                                       const std::vector<uint8_t>& is_bright, int nthreads)
{
    const int cw = C.nx;
    // Each row's sums along x are made in double and kept in float (each
    // over about 4k pixels of one row, the bright ones left out: round-off
    // 6e-8 of the sum, far inside fast's error), then summed in double onto
    // the cells: the rows' sums are h x cw x 3 values, half the memory in
    // float (12 MiB at 2048x1024 and k = 4; 200 MiB at 8K).
    std::vector<float> rows(size_t(s.h) * cw * 3, 0.0f);
    parallel_chunks(0, s.h, nthreads, [&](int64_t yb, int64_t ye) {
        std::vector<double> acc(size_t(cw) * 3);  // one row's sums, made once per chunk
        for (int64_t y = yb; y < ye; ++y) {
            std::fill(acc.begin(), acc.end(), 0.0);
            for (int x = 0; x < s.w; ++x) {
                const size_t i = size_t(y) * s.w + x;
                if (is_bright[i])
                    continue;
                const double v0 = s.c[0][i], v1 = s.c[1][i], v2 = s.c[2][i];
                double* o = acc.data() + size_t(C.ax.first[x]) * 3;
                for (int j = 0; j < 4; ++j, o += 3) {
                    const double wj = C.ax.w[x][j];
                    o[0] += wj * v0, o[1] += wj * v1, o[2] += wj * v2;
                }
            }
            std::copy(acc.begin(), acc.end(), &rows[size_t(y) * cw * 3]);
        }
    });
    std::vector<std::vector<double>> low(3, std::vector<double>(size_t(cw) * C.ny, 0.0));
    parallel_rows(0, C.ny, nthreads, [&](int64_t Y) {
        const auto [y0, y1] = C.ay.pixels_of(int(Y));
        for (int y = y0; y < y1; ++y) {
            const double wy = C.ay.w[y][int(Y) - C.ay.first[y]];
            const float* r = &rows[size_t(y) * cw * 3];
            for (int X = 0; X < cw; ++X)
                for (int c = 0; c < 3; ++c)
                    low[c][size_t(Y) * cw + X] += wy * r[X * 3 + c];
        }
    });
    return low;
}

// Convolve the cells with the kernel at cell offsets, centre included:
// conv_c(A) = sum over cells B of Kl(A - B) L_c(B), by FFT (fft_convolve).
// Returned three values a cell, interleaved.
std::vector<double> convolve_cells(std::vector<std::vector<double>> low, const Cells& C,
                                   int nthreads)
{
    fft_convolve(low, C.nx, C.ny, C.Rx, C.Ry,
                 [&](int dx, int dy) { return C.kernel_at(dx, dy); }, nthreads);
    const size_t nc = size_t(C.nx) * C.ny;
    std::vector<double> conv(nc * 3);
    for (size_t i = 0; i < nc; ++i)
        for (int c = 0; c < 3; ++c)
            conv[i * 3 + c] = low[c][i];
    return conv;
}

// Each pixel's own share through the low-resolution path, K~(p, p), for
// each place p in a cell: self[py k + px].
std::vector<double> own_shares(const Cells& C)
{
    const int k = C.k;
    std::vector<double> self(size_t(k) * k);
    for (int py = 0; py < k; ++py)
        for (int px = 0; px < k; ++px)
            self[size_t(py) * k + px] = C.ktilde(px, py, px, py);
    return self;
}

// The near field's sources, by row (x of each): pixels more than 2x the
// glow about them (estimated from the low-resolution sums at their nearest
// cell), times the part of the kernel's weight, W(q) of pi d^2 / 15 in all,
// that falls inside the image there (a pixel's share grows as less of the
// disc lies in the image).  W cancels: S(q) > 2 (sum / W) (W / (pi d^2/15)).
// And only where a source's own error, about 0.5 (k/d) S(q) / W, could
// exceed 1e-7 of the glow: with d far beyond the image (W << pi d^2/15)
// the first rule alone would take every pixel.
std::vector<std::vector<int>> near_sources(const Source& s, double d, const Cells& C,
                                           const std::vector<double>& conv,
                                           const std::vector<uint8_t>& is_bright, int nthreads,
                                           BloomReport& report)
{
    const double thr = std::max(2 / (kPi * d * d / 15), 2e-7 * d / C.k);
    std::vector<std::vector<int>> near_src(s.h);
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        for (int x = 0; x < s.w; ++x) {
            const size_t i = size_t(y) * s.w + x;
            if (is_bright[i])
                continue;
            const int X = C.ax.nearest(x), Y = C.ay.nearest(int(y));
            const double* c = &conv[(size_t(Y) * C.nx + X) * 3];
            const double sum = magnitude(c[0], c[1], c[2]);
            const double mag = magnitude(s, i);
            if (mag > thr * sum)
                near_src[y].push_back(x);
        }
    });
    size_t nnear = 0;
    for (const auto& r : near_src)
        nnear += r.size();
    report.near = int(std::min<size_t>(nnear, INT32_MAX));
    return near_src;
}

// Row y of add_near_field: every source within r0 = 2k rows, dk its
// table.
void add_near_row(int y, const Source& s, int k, const std::vector<std::vector<int>>& near_src,
                  const std::vector<float>& dk, std::vector<float> add[3])
{
    const int r0 = 2 * k, nr = 2 * r0 + 1;
    float* o0 = &add[0][size_t(y) * s.w];
    float* o1 = &add[1][size_t(y) * s.w];
    float* o2 = &add[2][size_t(y) * s.w];
    for (int qy = std::max(0, y - r0); qy <= std::min(s.h - 1, y + r0); ++qy)
        for (int qx : near_src[qy]) {
            const size_t q = size_t(qy) * s.w + qx;
            const float S0 = s.c[0][q], S1 = s.c[1][q], S2 = s.c[2][q];
            const float* t = &dk[(size_t((qy % k) * k + qx % k) * nr + y - qy + r0) * nr + r0 - qx];
            add_row3(o0, o1, o2, t, S0, S1, S2, std::max(0, qx - r0), std::min(s.w - 1, qx + r0));
        }
}

// The near-field correction: add_c(p) += (K - K~)(p, q) S_c(q) for each
// source q and every p within r0 = 2k of it.  K - K~ depends only on q's
// place in its cell and the offset p - q: tabulated,
// dk[(qy % k, qx % k)][offset].
void add_near_field(const Source& s, double d, const Cells& C,
                    const std::vector<std::vector<int>>& near_src, std::vector<float> add[3],
                    int nthreads)
{
    size_t nnear = 0;
    for (const auto& r : near_src)
        nnear += r.size();
    if (!nnear)
        return;
    const int k = C.k, r0 = 2 * k, nr = 2 * r0 + 1;
    std::vector<float> dk(size_t(k) * k * nr * nr, 0.0f);
    parallel_rows(0, int64_t(k) * k, nthreads, [&](int64_t ph) {
        // The source at (qx, qy) in the first cell, the other pixel
        // anywhere within r0.
        const int qx = int(ph % k), qy = int(ph / k);
        for (int oy = -r0; oy <= r0; ++oy)
            for (int ox = -r0; ox <= r0; ++ox)
                if (ox != 0 || oy != 0)
                    dk[(size_t(ph) * nr + oy + r0) * nr + ox + r0]
                        = float(kernel(std::hypot(double(ox), double(oy)), d)
                                - C.ktilde(qx + ox, qy + oy, qx, qy));
    });
    parallel_rows(0, s.h, nthreads,
                  [&](int64_t y) { add_near_row(int(y), s, k, near_src, dk, add); });
}

// Interpolate (Keys' cubic: the four cell rows onto the pixel row, then
// along it), take each pixel's own share out and the exact centre weight
// (0, or 1 kept) in, and divide by the exact weight sum:
//   g(p) = (sum_ab w_a(px) w_b(py) conv(a, b) + (centre - K~(p, p)) S(p)
//           + add(p)) / W(p),
// add(p) the exact parts (bright pixels, near fields), which g holds on
// entry and is overwritten by the glow.
void interpolate(const Source& s, const BloomParams& p, const Cells& C,
                 const std::vector<double>& conv, const std::vector<double>& self,
                 const std::vector<uint8_t>& is_bright, const WeightSums& W,
                 std::vector<float> g[3], int nthreads)
{
    const int k = C.k, cw = C.nx;
    const double centre = p.include_center ? 1.0 : 0.0;
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        std::vector<double> u(size_t(cw) * 3, 0.0);
        for (int jy = 0; jy < 4; ++jy) {
            const double wy = C.ay.w[y][jy];
            const double* c = &conv[size_t(C.ay.first[y] + jy) * cw * 3];
            for (int i = 0; i < cw * 3; ++i)
                u[i] += wy * c[i];
        }
        const double* selfrow = &self[size_t(y % k) * k];
        const WeightSums::Row wrow = W.row(int(y));
        for (int x = 0, px = 0; x < s.w; ++x, px = (px + 1 == k ? 0 : px + 1)) {
            const double* c = &u[size_t(C.ax.first[x]) * 3];
            const double* wx = C.ax.w[x].data();
            double v[3];
            for (int j = 0; j < 3; ++j)
                v[j] = wx[0] * c[j] + wx[1] * c[3 + j] + wx[2] * c[6 + j] + wx[3] * c[9 + j];
            const size_t i = size_t(y) * s.w + x;
            const double own = is_bright[i] ? 0.0 : centre - selfrow[px];
            const double dn = W.at(wrow, x);
            if (dn > 0) {
                const double inv = 1 / dn;
                for (int ch = 0; ch < 3; ++ch)
                    g[ch][i] = float((v[ch] + own * s.c[ch][i] + g[ch][i]) * inv);
            } else {
                for (int ch = 0; ch < 3; ++ch)
                    g[ch][i] = no_glow(s, p, ch, i);
            }
        }
    });
}

}  // namespace

void glow_fast(const Source& s, const BloomParams& p, double d, int k, std::vector<float> g[3],
               int nthreads, BloomReport& report)
{
    const Cells C(s.w, s.h, k, d);
    const Bright br = select_bright(s, d, 100, nthreads, report);
    const std::vector<double> conv = convolve_cells(splat(s, C, br.mask, nthreads), C, nthreads);
    const std::vector<double> self = own_shares(C);
    // The exact parts, in float, gathered in g: the bright pixels, then the
    // near field; interpolate adds the rest.
    const KernelTable K(d, p.include_center, s.w, s.h);
    add_bright(s.w, s.h, br.index, bright_values(s, br.index), d, K, g, nthreads);
    add_near_field(s, d, C, near_sources(s, d, C, conv, br.mask, nthreads, report), g, nthreads);
    interpolate(s, p, C, conv, self, br.mask, WeightSums(K, s.w, s.h), g, nthreads);
}

}  // namespace hdrfilm::bloom_pvt
