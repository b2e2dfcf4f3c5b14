// fft: the glow's numerators by FFT convolution in double (KISS FFT), the
// weight sums exactly by a summed-area table (bloom_pvt.h), the brightest
// pixels summed directly.  fft_convolve also serves fast's cells.  Its
// memory: one plane's row spectra and the kernel's (fft_memory), whatever
// the number of planes.
#include "bloom_pvt.h"

#include "hdrfilm/maths.h"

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

// A real row of even length N by KISS FFT's complex transform of N/2
// (kissfft.hh, header-only in Debian's libkissfft-dev; the compiled library
// Debian ships is float only, whose round-off of ~1e-7 of the total energy
// would swamp the dark pixels beside a sun), the two halves separated by
// Hermitian symmetry (Press et al., Numerical Recipes, 12.3): with
// z[n] = x[2n] + i x[2n+1] and Z its DFT,
//   X[k] = E[k] + W^k O[k],  E = (Z[k] + conj Z[N/2-k]) / 2,
//   O = (Z[k] - conj Z[N/2-k]) / 2i,  W = exp(-2 pi i / N),
// and back, E and O from X[k] and conj X[N/2-k].  A real row's spectrum is
// kept as its N/2 + 1 first values.  Unnormalised: forward then inverse
// multiplies by N/2.  Threads share the object, so N/2 comes from fft_size.
class RealFFT {
public:
    explicit RealFFT(int N) : m_H(N / 2), m_fwd(N / 2, false), m_inv(N / 2, true), m_tw(N / 2 + 1)
    {
        for (int k = 0; k <= m_H; ++k)
            m_tw[k] = std::polar(1.0, -kPi * k / m_H);
    }
    /// x: N reals -> X: N/2 + 1 values.  `z`: scratch of N/2.
    void forward(const double* x, cpx* X, cpx* z) const
    {
        m_fwd.transform(reinterpret_cast<const cpx*>(x), z);
        for (int k = 0; k <= m_H; ++k) {
            const cpx a = z[k % m_H], b = std::conj(z[(m_H - k) % m_H]);
            X[k] = 0.5 * (a + b) + m_tw[k] * (cpx(0, -0.5) * (a - b));
        }
    }
    /// X: N/2 + 1 values -> x: N reals, times N/2.  `z`: scratch of N/2.
    void inverse(const cpx* X, double* x, cpx* z) const
    {
        for (int k = 0; k < m_H; ++k) {
            const cpx a = X[k], b = std::conj(X[m_H - k]);
            z[k] = 0.5 * (a + b) + cpx(0, 0.5) * ((a - b) * std::conj(m_tw[k]));
        }
        m_inv.transform(z, reinterpret_cast<cpx*>(x));
    }

private:
    int m_H;
    kissfft<double> m_fwd, m_inv;
    std::vector<cpx> m_tw;
};

}  // namespace

// Each plane's linear convolution with the even kernel k(dx, dy) =
// k(-dx, dy) = k(dx, -dy), |dx| <= Rx, |dy| <= Ry, restricted to the image.
// Zero padding to M >= h + Ry, N >= w + Rx keeps the circular convolution
// from wrapping into the image.
//
// One plane at a time, in one buffer of h x (N/2 + 1) complex values
// (16 bytes each: some 0.75x the float size of a 3-channel frame): its
// rows' real FFTs; then, in blocks of 16 columns gathered into contiguous
// scratch, each column padded to M, transformed, multiplied by the
// kernel's spectrum, transformed back and its first h values put back (a
// column is read and written once, while it is in cache); then the rows
// back.  The padded rows never exist, nor a second copy of the plane.  The
// kernel's spectrum is real and even in u and v (the kernel is real and
// even on both axes): its quarter u <= M/2, v <= N/2 is kept.
void fft_convolve(int planes, int w, int h, int Rx, int Ry, const std::function<double(int, int)>& k,
                  const RowLoad& load, const RowStore& store, int nthreads)
{
    if (planes <= 0)
        return;
    const int M = fft_size(h + Ry), H = fft_size((w + Rx + 1) / 2), N = 2 * H, V = H + 1;
    const int MU = M / 2 + 1;
    const RealFFT rows(N);
    const kissfft<double> colf(M, false), coli(M, true);

    // The kernel's spectrum Kh(u, v): its rows' (real) spectra, then those
    // down the columns.
    std::vector<double> Kh(size_t(MU) * V);
    {
        const int ny = 2 * Ry + 1;  // <= M: no row wraps onto another
        std::vector<double> R(size_t(ny) * V);
        parallel_rows(0, ny, nthreads, [&](int64_t j) {
            std::vector<double> x(N, 0.0);
            std::vector<cpx> X(V), z(H);
            for (int dx = -Rx; dx <= Rx; ++dx)
                x[(dx + N) % N] = k(dx, int(j) - Ry);
            rows.forward(x.data(), X.data(), z.data());
            for (int v = 0; v < V; ++v)
                R[size_t(j) * V + v] = X[v].real();
        });
        parallel_rows(0, V, nthreads, [&](int64_t v) {
            std::vector<cpx> a(M, cpx(0, 0)), b(M);
            for (int j = 0; j < ny; ++j)
                a[(j - Ry + M) % M] = R[size_t(j) * V + v];
            colf.transform(a.data(), b.data());
            for (int u = 0; u < MU; ++u)
                Kh[size_t(u) * V + v] = b[u].real();
        });
    }

    const double scale = 1.0 / (double(M) * H);
    std::vector<cpx> buf(size_t(h) * V);
    const int B = 16;
    for (int a = 0; a < planes; ++a) {
        parallel_chunks(0, h, nthreads, [&](int64_t y0, int64_t y1) {
            std::vector<double> x(N);
            std::vector<cpx> z(H);
            for (int64_t y = y0; y < y1; ++y) {
                std::fill(x.begin(), x.end(), 0.0);
                load(a, int(y), x.data());
                rows.forward(x.data(), &buf[size_t(y) * V], z.data());
            }
        });
        parallel_chunks(0, (V + B - 1) / B, nthreads, [&](int64_t blk0, int64_t blk1) {
            std::vector<cpx> col(size_t(M) * B), out(M);
            for (int64_t blk = blk0; blk < blk1; ++blk) {
                const int v0 = int(blk) * B, nb = std::min(B, V - v0);
                for (int y = 0; y < h; ++y) {
                    const cpx* r = &buf[size_t(y) * V + v0];
                    for (int j = 0; j < nb; ++j)
                        col[size_t(j) * M + y] = r[j];
                }
                for (int j = 0; j < nb; ++j) {
                    cpx* c = &col[size_t(j) * M];
                    std::fill(c + h, c + M, cpx(0, 0));
                    colf.transform(c, out.data());
                    for (int u = 0; u < M; ++u)
                        out[u] *= Kh[size_t(u < MU ? u : M - u) * V + v0 + j];
                    coli.transform(out.data(), c);
                }
                for (int y = 0; y < h; ++y) {
                    cpx* r = &buf[size_t(y) * V + v0];
                    for (int j = 0; j < nb; ++j)
                        r[j] = col[size_t(j) * M + y];
                }
            }
        });
        parallel_chunks(0, h, nthreads, [&](int64_t y0, int64_t y1) {
            std::vector<double> x(N);
            std::vector<cpx> z(H);
            for (int64_t y = y0; y < y1; ++y) {
                rows.inverse(&buf[size_t(y) * V], x.data(), z.data());
                for (int i = 0; i < w; ++i)
                    x[i] *= scale;
                store(a, int(y), x.data());
            }
        });
    }
}

void fft_convolve(std::vector<std::vector<double>>& planes, int w, int h, int Rx, int Ry,
                  const std::function<double(int, int)>& k, int nthreads)
{
    fft_convolve(
        int(planes.size()), w, h, Rx, Ry, k,
        [&](int a, int y, double* row) { std::copy_n(&planes[a][size_t(y) * w], w, row); },
        [&](int a, int y, const double* row) { std::copy_n(row, w, &planes[a][size_t(y) * w]); },
        nthreads);
}

double fft_memory(int w, int h, int Rx, int Ry)
{
    const int M = fft_size(h + Ry), H = fft_size((w + Rx + 1) / 2), V = H + 1;
    return 16.0 * h * V + 8.0 * (M / 2 + 1) * V + 8.0 * (2 * Ry + 1) * V;
}

// fft: the numerators by FFT in double, the weight sums exactly.  Double
// round-off is ~1e-16 of the largest values, which a sun 10^9 times the
// darkest pixels would still lift to 1e-7 of them: pixels over 10^4 times
// the scene's level are summed directly (a sun is a handful of pixels).
// Each plane of S is read once, then overwritten by its numerators (in
// float, as the glow is kept), which become the glow.
void glow_fft(Source& s, const BloomParams& p, double d, std::vector<float> g[3], int nthreads,
              BloomReport& report)
{
    const KernelTable K(d, p.include_center, s.w, s.h);
    std::vector<size_t> bright = select_bright(s, d, 1e4, nthreads, report).index;
    const std::vector<float> values = bright_values(s, bright);
    for (int c = 0; c < 3; ++c)
        for (size_t i : bright)
            s.c[c][i] = 0;
    const int w = s.w;
    fft_convolve(
        3, s.w, s.h, K.Rx, K.Ry, [&](int dx, int dy) { return double(K.at(dx, dy)); },
        [&](int c, int y, double* row) {
            const float* in = &s.c[c][size_t(y) * w];
            for (int x = 0; x < w; ++x)
                row[x] = in[x];
        },
        [&](int c, int y, const double* row) {
            float* out = &s.c[c][size_t(y) * w];
            for (int x = 0; x < w; ++x)
                out[x] = float(row[x]);
        },
        nthreads);
    for (int c = 0; c < 3; ++c)
        g[c] = std::move(s.c[c]);
    add_bright(s.w, s.h, bright, values, d, K, g, nthreads);
    const WeightSums W(K, s.w, s.h);
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        const WeightSums::Row wrow = W.row(int(y));
        for (int x = 0; x < s.w; ++x) {
            const double inv = 1 / W.at(wrow, x);  // > 0: compute_glow saw that S glows
            const size_t i = size_t(y) * s.w + x;
            for (int c = 0; c < 3; ++c)
                g[c][i] = float(g[c][i] * inv);
        }
    });
}

}  // namespace hdrfilm::bloom_pvt
