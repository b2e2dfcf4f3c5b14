// hdrbloom's glow: pbrt's (1 - r/d)^4 filter, normalised by the weights
// inside the image.  Three ways to the same sum (see bloom.h):
//   direct -- the definition, O(N d^2), the reference;
//   fft    -- the numerators by FFT convolution (KISS FFT in double), the
//             weight sums exactly by a summed-area table;
//   fast   -- the sums at a resolution reduced by k (the kernel is smooth
//             and wide), splatted and interpolated with Keys' cubic, each
//             pixel's own share, the near field of bright pixels and the
//             weight sums exact.
// auto checks fast against direct on sampled pixels and falls back to fft.
#include "hdrfilm/parallel.h"
#include "hdrfilm/bloom.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/parallel.h>
#include <OpenImageIO/strutil.h>

#include <kissfft.hh>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <vector>

namespace hdrfilm {

using namespace OIIO;

bool parse_bloom_method(const std::string& s, BloomMethod& m)
{
    if (s == "direct")
        m = BloomMethod::Direct;
    else if (s == "fft")
        m = BloomMethod::FFT;
    else if (s == "fast")
        m = BloomMethod::Fast;
    else if (s == "auto")
        m = BloomMethod::Auto;
    else
        return false;
    return true;
}

const char* bloom_method_name(BloomMethod m)
{
    switch (m) {
    case BloomMethod::Direct: return "direct";
    case BloomMethod::FFT: return "fft";
    case BloomMethod::Fast: return "fast";
    case BloomMethod::Auto: return "auto";
    }
    return "?";
}

double bloom_radius_px(const BloomParams& p, int w, int h)
{
    return p.radius_px > 0 ? p.radius_px : p.radius * std::max(w, h) / 2.0;
}

namespace {

// pbrt's glow kernel.
inline double kernel(double r, double d)
{
    if (!(r < d))
        return 0.0;
    const double t = 1 - r / d, t2 = t * t;
    return t2 * t2;
}

// The kernel tabulated for the offsets that can occur in a w x h image,
// |dx| <= Rx = min(ceil d, w - 1), |dy| <= Ry = min(ceil d, h - 1) (d may
// exceed the image), with the centre left out unless `center`.
struct KernelTable {
    int Rx = 0, Ry = 0, nx = 1;
    std::vector<float> v;
    std::vector<int> halves;  // per row, see half()
    KernelTable(double d, bool center, int w, int h)
    {
        const int R = int(std::ceil(d));
        Rx = std::clamp(R, 0, w - 1), Ry = std::clamp(R, 0, h - 1), nx = 2 * Rx + 1;
        v.resize(size_t(nx) * (2 * Ry + 1));
        halves.resize(2 * Ry + 1);
        for (int dy = -Ry; dy <= Ry; ++dy)
            halves[dy + Ry] = std::min(Rx, int(std::ceil(std::sqrt(std::max(0.0, d * d - double(dy) * dy)))));
        for (int dy = -Ry; dy <= Ry; ++dy)
            for (int dx = -Rx; dx <= Rx; ++dx)
                v[size_t(dy + Ry) * nx + dx + Rx]
                    = (!center && dx == 0 && dy == 0)
                          ? 0.0f : float(kernel(std::sqrt(double(dx) * dx + double(dy) * dy), d));
    }
    /// Row dy, indexed by dx.
    const float* row(int dy) const { return &v[size_t(dy + Ry) * nx + Rx]; }
    float at(int dx, int dy) const { return row(dy)[dx]; }
    /// Half the disc's chord on row dy: no weight lies beyond |dx| > half.
    int half(int dy) const { return halves[dy + Ry]; }
};

// The weights that fall inside the image at each pixel, exactly: the sum
// of the table over the rectangle of offsets that stay inside, from its
// summed-area table (four lookups a pixel, in double).
class WeightSums {
public:
    WeightSums(const KernelTable& K, int w, int h)
        : m_K(K), m_w(w), m_h(h), m_sx(K.nx + 1), m_sat(size_t(K.nx + 1) * (2 * K.Ry + 2), 0.0)
    {
        for (int j = 0; j < 2 * K.Ry + 1; ++j)
            for (int i = 0; i < K.nx; ++i)
                m_sat[size_t(j + 1) * m_sx + i + 1] = K.v[size_t(j) * K.nx + i]
                    + m_sat[size_t(j) * m_sx + i + 1] + m_sat[size_t(j + 1) * m_sx + i]
                    - m_sat[size_t(j) * m_sx + i];
    }
    double at(int x, int y) const { return at(row(y), x); }

    // Offsets dx in [max(-Rx, -x), min(Rx, w-1-x)], likewise dy; as table
    // indices i = dx + Rx, the half-open [i0, i1).  A row's pair of
    // summed-area rows, then the columns: for loops along a row.
    struct Row {
        const double* hi;
        const double* lo;
    };
    Row row(int y) const
    {
        const int j0 = std::max(-m_K.Ry, -y) + m_K.Ry, j1 = std::min(m_K.Ry, m_h - 1 - y) + m_K.Ry + 1;
        return {&m_sat[size_t(j1) * m_sx], &m_sat[size_t(j0) * m_sx]};
    }
    double at(const Row& r, int x) const
    {
        const int i0 = std::max(-m_K.Rx, -x) + m_K.Rx, i1 = std::min(m_K.Rx, m_w - 1 - x) + m_K.Rx + 1;
        return (r.hi[i1] - r.lo[i1]) - (r.hi[i0] - r.lo[i0]);
    }

private:
    const KernelTable& m_K;
    int m_w, m_h, m_sx;
    std::vector<double> m_sat;
};

// The source S: three float planes (the glowing colour).
struct Source {
    int w = 0, h = 0;
    std::vector<float> c[3];
    float at(int ch, int x, int y) const { return c[ch][size_t(y) * w + x]; }
};

Source make_source(const ImageBuf& src, const BloomParams& p, int nthreads)
{
    Source s;
    const ROI roi = src.roi();
    s.w = roi.width(), s.h = roi.height();
    for (auto& v : s.c)
        v.resize(size_t(s.w) * s.h);
    const int nch = src.nchannels();
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        const float* px = static_cast<const float*>(src.pixeladdr(roi.xbegin, roi.ybegin + int(y)));
        for (int x = 0; x < s.w; ++x, px += nch) {
            double k = 1;
            if (p.threshold >= 0) {  // the excess above T feeds the glow
                double Y = p.luma[0] * px[0] + p.luma[1] * px[1] + p.luma[2] * px[2];
                k = Y > p.threshold ? (Y - p.threshold) / Y : 0.0;
            }
            for (int c = 0; c < 3; ++c)
                s.c[c][size_t(y) * s.w + x] = float(px[c] * k);
        }
    }, coarse(nthreads));
    return s;
}

// Where no weight falls (d < 1, or a 1x1 image without its centre) there
// is no glow: the blend then gives the input back.
inline float no_glow(const Source& s, const BloomParams& p, int c, size_t i)
{
    return p.threshold >= 0 ? 0.0f : s.c[c][i];
}

// The definition at one pixel, in double: the weighted sums `out` and the
// weight sum `den`, over the disc.
void direct_at(const Source& s, double d, const KernelTable& K, int x, int y,
               double out[3], double& den)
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
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        for (int x = 0; x < s.w; ++x) {
            double num[3], den;
            direct_at(s, d, K, x, int(y), num, den);
            const size_t i = size_t(y) * s.w + x;
            for (int c = 0; c < 3; ++c)
                g[c][i] = den > 0 ? float(num[c] / den) : no_glow(s, p, c, i);
        }
    }, coarse(nthreads));
}

// Smallest n' >= max(n, 2) whose factors are 2, 3 and 5: KISS FFT's own
// radices.  Any other radix, 1 included, runs its generic butterfly, which
// writes scratch inside the (shared, const) kissfft object: not thread-safe.
int fft_size(int n)
{
    for (int m = std::max(2, n);; ++m) {
        int r = m;
        for (int f : {2, 3, 5})
            while (r % f == 0)
                r /= f;
        if (r == 1)
            return m;
    }
}

// The few brightest pixels, whose share of the glow is summed exactly:
// those above `times` the scene's level, within a budget of direct work.
// FFT round-off and a reduced resolution both err in proportion to the
// largest values: without the sun in them, they err in proportion to the
// rest of the scene.  The level is the mean magnitude of the pixels below
// 100x the mean (a sun can hold most of the mean itself).
struct Bright {
    std::vector<size_t> index;  // the pixels
    std::vector<uint8_t> mask;  // 1 where a pixel is one of them
};

Bright select_bright(const Source& s, double d, double times, int nthreads, BloomReport* report)
{
    const size_t npix = s.c[0].size();
    std::vector<float> mag(npix);
    std::vector<double> rsum(s.h, 0.0), rlevel(s.h, 0.0);  // per row
    std::vector<size_t> rcount(s.h, 0);
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        for (size_t i = size_t(y) * s.w; i < size_t(y + 1) * s.w; ++i) {
            mag[i] = std::max({std::abs(s.c[0][i]), std::abs(s.c[1][i]), std::abs(s.c[2][i])});
            rsum[y] += mag[i];
        }
    }, coarse(nthreads));
    double mean = 0;
    for (double v : rsum)
        mean += v;
    mean /= double(npix);
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        for (size_t i = size_t(y) * s.w; i < size_t(y + 1) * s.w; ++i)
            if (mag[i] <= 100 * mean)
                rlevel[y] += mag[i], ++rcount[y];
    }, coarse(nthreads));
    double level = 0;
    size_t nlevel = 0;
    for (int y = 0; y < s.h; ++y)
        level += rlevel[y], nlevel += rcount[y];
    level = nlevel ? level / double(nlevel) : mean;
    const size_t budget = size_t(std::max(0.0, 4e8 / (3.2 * d * d + 1)));
    Bright b;
    b.mask.assign(npix, 0);
    if (!(level > 0))
        return b;
    const double over = times * level;
    std::vector<std::vector<size_t>> rows(s.h);
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        for (size_t i = size_t(y) * s.w; i < size_t(y + 1) * s.w; ++i)
            if (mag[i] > over)
                rows[y].push_back(i);
    }, coarse(nthreads));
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
    if (report)
        report->splatted = int(b.index.size());
    return b;
}

// num[c][i] += f(|p_i - q|) S_c(q) over the bright pixels q: along each
// row, the chord of the disc.  T = double for fft; float for fast, whose
// own error is far above float round-off (and twice the speed).
template <typename T>
void add_bright(const Source& s, const std::vector<size_t>& bright, double d, const KernelTable& K,
                std::vector<T> num[3], int nthreads)
{
    if (bright.empty())
        return;
    const int R = int(std::ceil(d));
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        T* o0 = &num[0][size_t(y) * s.w];
        T* o1 = &num[1][size_t(y) * s.w];
        T* o2 = &num[2][size_t(y) * s.w];
        for (size_t q : bright) {
            const int qx = int(q % s.w), qy = int(q / s.w);
            const int dy = int(y) - qy;
            if (dy < -R || dy > R)
                continue;
            const int half = K.half(dy);
            const float* krow = K.row(dy) - qx;
            const T v0 = s.c[0][q], v1 = s.c[1][q], v2 = s.c[2][q];
            const int x1 = std::min(s.w - 1, qx + half);
            for (int x = std::max(0, qx - half); x <= x1; ++x) {
                const T f = krow[x];
                o0[x] += f * v0, o1[x] += f * v1, o2[x] += f * v2;
            }
        }
    }, coarse(nthreads));
}

using cpx = std::complex<double>;

// A 2-D complex FFT of M x N, in place, in double: KISS FFT's C++ template
// (kissfft.hh, header-only in Debian's libkissfft-dev; the compiled library
// Debian ships is float only, whose round-off of ~1e-7 of the total energy
// would swamp the dark pixels beside a sun).  Rows, then columns in blocks
// of 8 gathered into contiguous buffers; both shared out among threads.
// Unnormalised: forward then inverse multiplies by M N.  Threads share the
// two kissfft objects, so M and N must come from fft_size.
class FFT2 {
public:
    FFT2(int M, int N, bool inverse) : m_M(M), m_N(N), m_rows(N, inverse), m_cols(M, inverse) {}

    /// Rows from `rows` on are zero (their row transforms are skipped),
    /// and only the first `cols` columns are wanted.
    void transform(cpx* a, int nthreads, int rows = -1, int cols = -1) const
    {
        rows = rows < 0 ? m_M : rows, cols = cols < 0 ? m_N : cols;
        // Scratch per thread, kept between calls.
        thread_local std::vector<cpx> in, out;
        parallel_for(int64_t(0), int64_t(rows), [&](int64_t y) {
            out.resize(m_N);
            m_rows.transform(a + y * m_N, out.data());
            std::copy(out.begin(), out.begin() + m_N, a + y * m_N);
        }, coarse(nthreads));
        const int B = 8;
        parallel_for(int64_t(0), int64_t((cols + B - 1) / B), [&](int64_t b) {
            const int x0 = int(b) * B, nb = std::min(B, cols - x0);
            in.resize(size_t(m_M) * B), out.resize(m_M);
            for (int y = 0; y < m_M; ++y)
                for (int j = 0; j < nb; ++j)
                    in[size_t(j) * m_M + y] = a[size_t(y) * m_N + x0 + j];
            for (int j = 0; j < nb; ++j) {
                m_cols.transform(&in[size_t(j) * m_M], out.data());
                for (int y = 0; y < m_M; ++y)
                    a[size_t(y) * m_N + x0 + j] = out[y];
            }
        }, coarse(nthreads));
    }

private:
    int m_M, m_N;
    kissfft<double> m_rows, m_cols;
};

// Each of `planes` (w x h reals) becomes its linear convolution with the
// even kernel k(dx, dy) = k(-dx, -dy), |dx| <= Rx, |dy| <= Ry, restricted
// to the image.  Zero padding to M >= h + Ry, N >= w + Rx keeps the
// circular convolution from wrapping into the image.
//
// Real planes travel two to a complex transform, z = a + i b: the kernel
// being real and even, its spectrum K^ is real, so IFFT(FFT(z) K^) =
// a*k + i b*k exactly, with no unpacking.  The kernel itself rides with the
// first plane, K^ and that plane's spectrum then separated by Hermitian
// symmetry, F(u) = (Z(u) + conj Z(-u)) / 2, i G(u) = (Z(u) - conj Z(-u)) / 2.
void fft_convolve(std::vector<std::vector<double>>& planes, int w, int h, int Rx, int Ry,
                  const std::function<double(int, int)>& k, int nthreads)
{
    const int P = int(planes.size());
    if (P == 0)
        return;
    const int M = fft_size(h + Ry), N = fft_size(w + Rx);
    const size_t MN = size_t(M) * N;
    const FFT2 fwd(M, N, false), inv(M, N, true);

    // Forward: (kernel, plane 0), (1, 2), (3, 4), ...
    // Every pass over the M x N arrays runs over rows, shared out.
    auto rows = [&](int n, const std::function<void(int)>& f) {
        parallel_for(int64_t(0), int64_t(n), [&](int64_t y) { f(int(y)); }, coarse(nthreads));
    };
    auto load = [&](std::vector<cpx>& z, int a, int b) {
        z.resize(MN);
        rows(M, [&](int y) {
            cpx* o = &z[size_t(y) * N];
            std::fill(o, o + N, cpx(0, 0));
            if (y < h)
                for (int x = 0; x < w; ++x)
                    o[x] = cpx(a >= 0 ? planes[a][size_t(y) * w + x] : 0.0,
                               b >= 0 ? planes[b][size_t(y) * w + x] : 0.0);
        });
    };
    // Round-off in a shared transform is relative to both signals, so the
    // kernel is scaled to plane 0's size first, by a power of two (exact).
    double kk = 0, pp = 0;
    for (int dy = -Ry; dy <= Ry; ++dy)
        for (int dx = -Rx; dx <= Rx; ++dx)
            kk += k(dx, dy) * k(dx, dy);
    for (double v : planes[0])
        pp += v * v;
    const double kscale = (kk > 0 && pp > 0 && std::isfinite(pp))
                              ? std::ldexp(1.0, int(std::lround(0.5 * std::log2(pp / kk)))) : 1.0;
    std::vector<cpx> z0;
    load(z0, -1, 0);
    for (int dy = -Ry; dy <= Ry; ++dy)
        for (int dx = -Rx; dx <= Rx; ++dx)
            z0[size_t((dy + M) % M) * N + (dx + N) % N].real(k(dx, dy) * kscale);
    fwd.transform(z0.data(), nthreads);
    std::vector<double> K(MN);  // the kernel's spectrum (real)
    std::vector<cpx> s0(MN);     // plane 0's
    rows(M, [&](int u) {
        for (int v = 0; v < N; ++v) {
            const cpx Z = z0[size_t(u) * N + v];
            const cpx Zc = std::conj(z0[size_t((M - u) % M) * N + (N - v) % N]);
            K[size_t(u) * N + v] = 0.5 * (Z + Zc).real() / kscale;
            s0[size_t(u) * N + v] = (Z - Zc) * cpx(0, -0.5);
        }
    });
    z0 = std::vector<cpx>();

    // Convolve, inverse, and store: z holds a*k + i b*k.
    const double scale = 1.0 / double(MN);
    auto store = [&](std::vector<cpx>& z, int a, int b) {
        inv.transform(z.data(), nthreads, -1, w);
        rows(h, [&](int y) {
            for (int x = 0; x < w; ++x) {
                const cpx v = z[size_t(y) * N + x] * scale;
                if (a >= 0)
                    planes[a][size_t(y) * w + x] = v.real();
                if (b >= 0)
                    planes[b][size_t(y) * w + x] = v.imag();
            }
        });
    };
    // z *= K, or z = (s0 + i z) K.
    auto times_kernel = [&](std::vector<cpx>& z, bool with_s0) {
        rows(M, [&](int u) {
            for (size_t i = size_t(u) * N; i < size_t(u + 1) * N; ++i)
                z[i] = (with_s0 ? s0[i] + cpx(0, 1) * z[i] : z[i]) * K[i];
        });
    };
    std::vector<cpx> z;
    for (int a = 1; a + 1 < P; a += 2) {
        load(z, a, a + 1);
        fwd.transform(z.data(), nthreads, h);
        times_kernel(z, false);
        store(z, a, a + 1);
    }
    // Plane 0, with the last plane if that was left without a partner.
    if (P % 2 == 0) {
        load(z, P - 1, -1);
        fwd.transform(z.data(), nthreads, h);
        times_kernel(z, true);
        store(z, 0, P - 1);
    } else {
        times_kernel(s0, false);
        store(s0, 0, -1);
    }
}

// fft: the numerators by FFT in double, the weight sums exactly.  Double
// round-off is ~1e-16 of the largest values, which a sun 10^9 times the
// darkest pixels would still lift to 1e-7 of them: pixels over 10^4 times
// the scene's level are summed directly (a sun is a handful of pixels).
void glow_fft(const Source& s, const BloomParams& p, double d, std::vector<float> g[3],
              int nthreads, BloomReport* report)
{
    const KernelTable K(d, p.include_center, s.w, s.h);
    const Bright br = select_bright(s, d, 1e4, nthreads, report);
    std::vector<std::vector<double>> num(3);
    for (int c = 0; c < 3; ++c) {
        num[c].assign(s.c[c].begin(), s.c[c].end());
        for (size_t i : br.index)
            num[c][i] = 0;
    }
    fft_convolve(num, s.w, s.h, K.Rx, K.Ry, [&](int dx, int dy) { return double(K.at(dx, dy)); },
                 nthreads);
    add_bright(s, br.index, d, K, num.data(), nthreads);
    const WeightSums W(K, s.w, s.h);
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        for (int x = 0; x < s.w; ++x) {
            const double den = W.at(x, int(y));
            const size_t i = size_t(y) * s.w + x;
            for (int c = 0; c < 3; ++c)
                g[c][i] = den > 0 ? float(num[c][i] / den) : no_glow(s, p, c, i);
        }
    }, coarse(nthreads));
}

// The reduction factor for fast: the kernel radius stays >= 32 cells (at
// factor 1, fast is the FFT itself), and k <= 16, which bounds the
// near-field table (k^2 (4k+1)^2 values) whatever d is.
int fast_factor_for(double d) { return std::clamp(int(d / 32), 1, 16); }

using Points = std::vector<std::pair<int, int>>;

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
void glow_fast(const Source& s, const BloomParams& p, double d, int k, std::vector<float> g[3],
               int nthreads, BloomReport* report)
{
    const CellAxis ax(s.w, k), ay(s.h, k);
    const int cw = ax.n, chh = ay.n;
    const size_t nc = size_t(cw) * chh, npix = size_t(s.w) * s.h;
    const Bright br = select_bright(s, d, 100, nthreads, report);
    const std::vector<size_t>& bright = br.index;
    const std::vector<uint8_t>& is_bright = br.mask;

    // Splat: rows onto cell columns, then those onto cell rows (the three
    // planes of S; the weight sums are exact, below).
    std::vector<double> rows(size_t(s.h) * cw * 3, 0.0);
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        double* r = &rows[size_t(y) * cw * 3];
        for (int x = 0; x < s.w; ++x) {
            const size_t i = size_t(y) * s.w + x;
            if (is_bright[i])
                continue;
            const double v0 = s.c[0][i], v1 = s.c[1][i], v2 = s.c[2][i];
            double* o = r + size_t(ax.first[x]) * 3;
            for (int j = 0; j < 4; ++j, o += 3) {
                const double wj = ax.w[x][j];
                o[0] += wj * v0, o[1] += wj * v1, o[2] += wj * v2;
            }
        }
    }, coarse(nthreads));
    std::vector<std::vector<double>> low(3, std::vector<double>(nc, 0.0));
    parallel_for(int64_t(0), int64_t(chh), [&](int64_t Y) {
        const auto [y0, y1] = ay.pixels_of(int(Y));
        for (int y = y0; y < y1; ++y) {
            const double wy = ay.w[y][int(Y) - ay.first[y]];
            const double* r = &rows[size_t(y) * cw * 3];
            for (int X = 0; X < cw; ++X)
                for (int c = 0; c < 3; ++c)
                    low[c][size_t(Y) * cw + X] += wy * r[X * 3 + c];
        }
    }, coarse(nthreads));
    rows = std::vector<double>();

    // The convolution at low resolution, by FFT, centre included.
    // The kernel at cell offsets, tabulated as far as the grid reaches (d
    // may exceed the image), by its formula beyond.
    const int Rl = int(std::ceil(d / k));
    const int Rlx = std::min(Rl, cw - 1), Rly = std::min(Rl, chh - 1), nlx = 2 * Rlx + 1;
    auto kcell = [&](int dx, int dy) { return kernel(k * std::sqrt(double(dx) * dx + double(dy) * dy), d); };
    std::vector<double> Kl(size_t(nlx) * (2 * Rly + 1));
    for (int dy = -Rly; dy <= Rly; ++dy)
        for (int dx = -Rlx; dx <= Rlx; ++dx)
            Kl[size_t(dy + Rly) * nlx + dx + Rlx] = kcell(dx, dy);
    auto klow = [&](int dx, int dy) {
        return (std::abs(dx) > Rlx || std::abs(dy) > Rly) ? kcell(dx, dy)
                                                         : Kl[size_t(dy + Rly) * nlx + dx + Rlx];
    };
    // K~ between pixels p and q, anywhere (the weights hold outside the
    // image too): sum over cell offsets of the axes' weight correlations
    // times Kl.
    auto ktilde = [&](int px, int py, int qx, int qy) {
        int fpx, fpy, fqx, fqy;
        std::array<double, 4> wpx, wpy, wqx, wqy;
        CellAxis::place(px, k, fpx, wpx), CellAxis::place(py, k, fpy, wpy);
        CellAxis::place(qx, k, fqx, wqx), CellAxis::place(qy, k, fqy, wqy);
        double cx[7], cy[7], kt = 0;
        cross_weights(wpx, wqx, cx), cross_weights(wpy, wqy, cy);
        const int D0x = fpx - fqx, D0y = fpy - fqy;
        for (int Dy = -3; Dy <= 3; ++Dy)
            for (int Dx = -3; Dx <= 3; ++Dx)
                kt += cx[Dx + 3] * cy[Dy + 3] * klow(D0x + Dx, D0y + Dy);
        return kt;
    };
    fft_convolve(low, cw, chh, Rlx, Rly, klow, nthreads);
    std::vector<double> conv(nc * 3);
    for (size_t i = 0; i < nc; ++i)
        for (int c = 0; c < 3; ++c)
            conv[i * 3 + c] = low[c][i];
    low = {};

    // Each pixel's own share through the low-resolution path, for each
    // place in a cell.
    std::vector<double> self(size_t(k) * k);
    for (int py = 0; py < k; ++py)
        for (int px = 0; px < k; ++px)
            self[size_t(py) * k + px] = ktilde(px, py, px, py);

    std::vector<float> add[3];
    for (auto& a : add)
        a.assign(npix, 0.0f);
    const KernelTable KT(d, p.include_center, s.w, s.h);
    add_bright(s, bright, d, KT, add, nthreads);

    // The near field.  Sources: pixels more than 2x the glow about them
    // (estimated from the low-resolution sums at their nearest cell), times
    // the part of the kernel's weight, W(q) of pi d^2 / 15 in all, that falls
    // inside the image there (a pixel's share grows as less of the disc
    // lies in the image).  W cancels: S(q) > 2 (sum / W) (W / (pi d^2/15)).
    // And only where a source's own error, about 0.5 (k/d) S(q) / W, could
    // exceed 1e-7 of the glow: with d far beyond the image (W << pi d^2/15)
    // the first rule alone would take every pixel.
    const int r0 = 2 * k;
    const double thr = std::max(2 / (M_PI * d * d / 15), 2e-7 * d / k);
    std::vector<std::vector<int>> near_src(s.h);  // by row: x of each source
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        for (int x = 0; x < s.w; ++x) {
            const size_t i = size_t(y) * s.w + x;
            if (is_bright[i])
                continue;
            const int X = ax.first[x] + 1 + (ax.w[x][2] > ax.w[x][1]);
            const int Y = ay.first[y] + 1 + (ay.w[y][2] > ay.w[y][1]);
            const double* c = &conv[(size_t(Y) * cw + X) * 3];
            const double sum = std::max(std::max(std::abs(c[0]), std::abs(c[1])), std::abs(c[2]));
            const double mag = std::max(std::max(std::abs(s.c[0][i]), std::abs(s.c[1][i])), std::abs(s.c[2][i]));
            if (mag > thr * sum)
                near_src[y].push_back(x);
        }
    }, coarse(nthreads));
    size_t nnear = 0;
    for (const auto& r : near_src)
        nnear += r.size();
    if (report)
        report->near = int(std::min<size_t>(nnear, INT32_MAX));
    // K - K~ depends only on q's place in its cell and the offset p - q:
    // tabulated, dk[(qy % k, qx % k)][offset].
    const int nr = 2 * r0 + 1;
    std::vector<float> dk;
    if (nnear) {
        dk.assign(size_t(k) * k * nr * nr, 0.0f);
        parallel_for(int64_t(0), int64_t(k) * k, [&](int64_t ph) {
            // The source at (qx, qy) in the first cell, the other pixel
            // anywhere within r0.
            const int qx = int(ph % k), qy = int(ph / k);
            for (int oy = -r0; oy <= r0; ++oy)
                for (int ox = -r0; ox <= r0; ++ox)
                    if (ox != 0 || oy != 0)
                        dk[(size_t(ph) * nr + oy + r0) * nr + ox + r0]
                            = float(kernel(std::hypot(double(ox), double(oy)), d)
                                    - ktilde(qx + ox, qy + oy, qx, qy));
        }, coarse(nthreads));
    }
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t py) {
        const int y = int(py);
        for (int qy = std::max(0, y - r0); qy <= std::min(s.h - 1, y + r0); ++qy)
            for (int qx : near_src[qy]) {
                const size_t q = size_t(qy) * s.w + qx;
                const float S0 = s.c[0][q], S1 = s.c[1][q], S2 = s.c[2][q];
                const float* t = &dk[(size_t((qy % k) * k + qx % k) * nr + y - qy + r0) * nr + r0 - qx];
                float* o0 = &add[0][size_t(y) * s.w];
                float* o1 = &add[1][size_t(y) * s.w];
                float* o2 = &add[2][size_t(y) * s.w];
                for (int x = std::max(0, qx - r0); x <= std::min(s.w - 1, qx + r0); ++x)
                    o0[x] += t[x] * S0, o1[x] += t[x] * S1, o2[x] += t[x] * S2;
            }
    }, coarse(nthreads));

    // Interpolate (the four cell rows onto the pixel row, then along it),
    // take each pixel's own share out and the exact centre weight (0, or 1
    // kept) in, and divide.
    const double centre = p.include_center ? 1.0 : 0.0;
    const WeightSums W(KT, s.w, s.h);  // the weight sums, exactly
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        std::vector<double> u(size_t(cw) * 3, 0.0);
        for (int jy = 0; jy < 4; ++jy) {
            const double wy = ay.w[y][jy];
            const double* c = &conv[size_t(ay.first[y] + jy) * cw * 3];
            for (int i = 0; i < cw * 3; ++i)
                u[i] += wy * c[i];
        }
        const double* selfrow = &self[size_t(y % k) * k];
        const WeightSums::Row wrow = W.row(int(y));
        for (int x = 0, px = 0; x < s.w; ++x, px = (px + 1 == k ? 0 : px + 1)) {
            const double* c = &u[size_t(ax.first[x]) * 3];
            const double* wx = ax.w[x].data();
            double v[3];
            for (int j = 0; j < 3; ++j)
                v[j] = wx[0] * c[j] + wx[1] * c[3 + j] + wx[2] * c[6 + j] + wx[3] * c[9 + j];
            const size_t i = size_t(y) * s.w + x;
            const double own = is_bright[i] ? 0.0 : centre - selfrow[px];
            const double dn = W.at(wrow, x);
            if (dn > 0) {
                const double inv = 1 / dn;
                for (int ch = 0; ch < 3; ++ch)
                    g[ch][i] = float((v[ch] + own * s.c[ch][i] + add[ch][i]) * inv);
            } else {
                for (int ch = 0; ch < 3; ++ch)
                    g[ch][i] = no_glow(s, p, ch, i);
            }
        }
    }, coarse(nthreads));
}

// Largest error of the result over sampled pixels, relative to the mean
// luminance: |glow - direct| times the weight, with which the glow enters.
// Where auto checks: a stratified 12x8 grid, the corners, rings around the
// brightest pixel, and in each of 8x4 blocks the pixel of brightest glow
// (where an error relative to the glow weighs most against the mean) and
// the brightest pixel with its neighbours k and 2k away (where fast's near
// field errs most).
Points check_points(const Source& s, double d, int k, const std::vector<float> g[3])
{
    Points pts;
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 12; ++i)
            pts.emplace_back(int((i + 0.5) * s.w / 12), int((j + 0.5) * s.h / 8));
    pts.emplace_back(0, 0), pts.emplace_back(s.w - 1, s.h - 1);
    pts.emplace_back(s.w - 1, 0), pts.emplace_back(0, s.h - 1);
    size_t bi = 0;  // the brightest pixel
    for (size_t i = 0; i < s.c[0].size(); ++i)
        if (s.c[1][i] > s.c[1][bi])
            bi = i;
    const int bx = int(bi % s.w), by = int(bi / s.w);
    for (int a = 0; a < 8; ++a)
        for (double rr : {1.0, 0.25 * d, 0.75 * d, 1.1 * d}) {
            int x = std::clamp(int(bx + rr * std::cos(a * 0.785)), 0, s.w - 1);
            int y = std::clamp(int(by + rr * std::sin(a * 0.785)), 0, s.h - 1);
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
                    const float v = std::max(std::max(std::abs(g[0][q]), std::abs(g[1][q])), std::abs(g[2][q]));
                    const float u = std::max(std::max(std::abs(s.c[0][q]), std::abs(s.c[1][q])), std::abs(s.c[2][q]));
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

double sampled_error(const Source& s, const BloomParams& p, double d, std::vector<float> g[3],
                     const Points& pts)
{
    double meanY = 0;
    for (size_t i = 0; i < s.c[0].size(); ++i)
        meanY += std::abs(p.luma[0] * s.c[0][i] + p.luma[1] * s.c[1][i] + p.luma[2] * s.c[2][i]);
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

bool write_result(ImageBuf& dst, const ImageBuf& src, const Source& s, std::vector<float> g[3],
                  const BloomParams& p, bool blend, int nthreads)
{
    ImageSpec spec = src.spec();
    spec.set_format(TypeFloat);
    ImageBuf out(spec);
    const ROI roi = src.roi();
    const int nch = src.nchannels();
    const double w = p.weight;
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        const float* in = static_cast<const float*>(src.pixeladdr(roi.xbegin, roi.ybegin + int(y)));
        float* o = static_cast<float*>(out.pixeladdr(roi.xbegin, roi.ybegin + int(y)));
        for (int x = 0; x < s.w; ++x, in += nch, o += nch) {
            const size_t i = size_t(y) * s.w + x;
            for (int c = 0; c < nch; ++c) {
                if (c >= 3) {
                    o[c] = in[c];  // alpha and others, as they were
                } else if (!blend) {
                    o[c] = g[c][i];
                } else {
                    double v = p.threshold >= 0 ? in[c] + w * g[c][i]
                                                : (1 - w) * in[c] + w * g[c][i];
                    o[c] = std::isfinite(v) ? float(std::clamp(v, -3.0e38, 3.0e38)) : 0.0f;
                }
            }
        }
    }, coarse(nthreads));
    dst = std::move(out);
    return true;
}

bool compute_glow(const Source& s, const BloomParams& p, BloomMethod method, int nthreads,
                  BloomReport* report, int factor, std::vector<float> g[3])
{
    const double d = bloom_radius_px(p, s.w, s.h);
    for (int c = 0; c < 3; ++c)
        g[c].assign(s.c[c].size(), 0.0f);
    BloomReport rep;
    if (method == BloomMethod::Auto) {
        const double direct_cost = double(s.w) * s.h * 3.2 * d * d;
        if (d < 1 || direct_cost < 3e7) {
            method = BloomMethod::Direct;
        } else {
            // fast, checked against the definition at sampled pixels, else
            // fft.  The check samples some 250 pixels, so it must pass with
            // a margin of 2: on the eight held-in scenes the worst pixel
            // erred 1.0-1.5x the worst sampled one, 2.5x where both were a
            // tenth of the tolerance (bench_bloom --auto-check).
            const int k = fast_factor_for(d);
            if (k >= 2) {
                glow_fast(s, p, d, k, g, nthreads, &rep);
                rep.checked_error = sampled_error(s, p, d, g, check_points(s, d, k, g));
                if (2 * rep.checked_error <= p.tolerance) {
                    rep.used = BloomMethod::Fast;
                    rep.factor = k;
                    if (report)
                        *report = rep;
                    return true;
                }
                rep.near = rep.splatted = 0;
            }
            method = BloomMethod::FFT;
        }
    }
    rep.used = method;
    switch (method) {
    case BloomMethod::Direct: glow_direct(s, p, d, g, nthreads); break;
    case BloomMethod::FFT: glow_fft(s, p, d, g, nthreads, &rep); break;
    case BloomMethod::Fast:
        rep.factor = factor > 0 ? factor : fast_factor_for(d);
        if (rep.factor > 1)
            glow_fast(s, p, d, rep.factor, g, nthreads, &rep);
        else
            glow_fft(s, p, d, g, nthreads, &rep);
        break;
    case BloomMethod::Auto: break;
    }
    if (report)
        *report = rep;
    return true;
}

}  // namespace

bool bloom_glow(ImageBuf& glow, const ImageBuf& src, const BloomParams& p, BloomMethod method,
                int nthreads, BloomReport* report, int fast_factor)
{
    if (src.nchannels() < 3 || src.spec().format != TypeFloat) {
        glow.errorfmt("bloom needs a float image with 3 colour channels");
        return false;
    }
    Source s = make_source(src, p, nthreads);
    std::vector<float> g[3];
    compute_glow(s, p, method, nthreads, report, fast_factor, g);
    return write_result(glow, src, s, g, p, false, nthreads);
}

bool bloom(ImageBuf& dst, const ImageBuf& src, const BloomParams& p, int nthreads,
           BloomReport* report)
{
    if (src.nchannels() < 3 || src.spec().format != TypeFloat) {
        dst.errorfmt("bloom needs a float image with 3 colour channels");
        return false;
    }
    Source s = make_source(src, p, nthreads);
    std::vector<float> g[3];
    compute_glow(s, p, p.method, nthreads, report, 0, g);
    return write_result(dst, src, s, g, p, true, nthreads);
}

}  // namespace hdrfilm
