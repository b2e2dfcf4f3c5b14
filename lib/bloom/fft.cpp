// fft: the glow's numerators by FFT convolution in double (KISS FFT), the
// weight sums exactly by a summed-area table (bloom_pvt.h), the brightest
// pixels summed directly.  fft_convolve also serves fast's cells.
#include "bloom_pvt.h"

#include <kissfft.hh>

#include <complex>

namespace hdrfilm::bloom_pvt {

namespace {

using cpx = std::complex<double>;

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
        // Scratch per chunk of rows or column blocks.  (Per-thread scratch,
        // thread_local on OIIO's pool threads, outlived every caller and was
        // reported as a leak by LeakSanitizer.)
        OIIO::parallel_for_chunked(0, rows, 0, [&](int64_t y0, int64_t y1) {
            std::vector<cpx> out(m_N);
            for (int64_t y = y0; y < y1; ++y) {
                m_rows.transform(a + y * m_N, out.data());
                std::copy(out.begin(), out.begin() + m_N, a + y * m_N);
            }
        }, coarse(nthreads));
        const int B = 8;
        OIIO::parallel_for_chunked(0, (cols + B - 1) / B, 0, [&](int64_t b0, int64_t b1) {
            std::vector<cpx> in(size_t(m_M) * B), out(m_M);
            for (int64_t b = b0; b < b1; ++b) {
                const int x0 = int(b) * B, nb = std::min(B, cols - x0);
                for (int y = 0; y < m_M; ++y)
                    for (int j = 0; j < nb; ++j)
                        in[size_t(j) * m_M + y] = a[size_t(y) * m_N + x0 + j];
                for (int j = 0; j < nb; ++j) {
                    m_cols.transform(&in[size_t(j) * m_M], out.data());
                    for (int y = 0; y < m_M; ++y)
                        a[size_t(y) * m_N + x0 + j] = out[y];
                }
            }
        }, coarse(nthreads));
    }

private:
    int m_M, m_N;
    kissfft<double> m_rows, m_cols;
};

}  // namespace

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
    auto load = [&](std::vector<cpx>& z, int a, int b) {
        z.resize(MN);
        parallel_rows(0, M, nthreads, [&](int64_t y) {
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
    parallel_rows(0, M, nthreads, [&](int64_t u) {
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
        parallel_rows(0, h, nthreads, [&](int64_t y) {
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
        parallel_rows(0, M, nthreads, [&](int64_t u) {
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
              int nthreads, BloomReport& report)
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
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        for (int x = 0; x < s.w; ++x) {
            const double den = W.at(x, int(y));
            const size_t i = size_t(y) * s.w + x;
            for (int c = 0; c < 3; ++c)
                g[c][i] = den > 0 ? float(num[c][i] / den) : no_glow(s, p, c, i);
        }
    });
}

}  // namespace hdrfilm::bloom_pvt
