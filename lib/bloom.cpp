// hdrbloom's glow: pbrt's (1 - r/d)^4 filter, normalised by the weights
// inside the image.  Three ways to the same sum (see bloom.h):
//   direct -- the definition, O(N d^2), the reference;
//   fft    -- convolution by FFT (KISS FFT, float), with the few brightest
//             pixels summed directly: float FFT round-off is ~1e-7 of the
//             total energy, which a sun would spread over the dark pixels;
//   fast   -- the sums at a resolution reduced by k (the kernel is smooth
//             and wide), bilinear back up, the centre term removed exactly.
// auto checks fast against direct on sampled pixels and falls back.
#include "hdrfilm/parallel.h"
#include "hdrfilm/bloom.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/parallel.h>
#include <OpenImageIO/strutil.h>

#include <kiss_fft.h>
#include <kiss_fftr.h>

#include <algorithm>
#include <atomic>
#include <cmath>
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
inline double kernel(double r, double d) { return r < d ? std::pow(1 - r / d, 4) : 0.0; }

// The kernel tabulated for offsets -R..R (R = ceil d), row-major, with the
// centre left out unless `center`.
std::vector<float> kernel_table(double d, bool center)
{
    const int R = int(std::ceil(d)), n = 2 * R + 1;
    std::vector<float> K(size_t(n) * n);
    for (int dy = -R; dy <= R; ++dy)
        for (int dx = -R; dx <= R; ++dx)
            K[size_t(dy + R) * n + dx + R]
                = (!center && dx == 0 && dy == 0)
                      ? 0.0f : float(kernel(std::sqrt(double(dx) * dx + double(dy) * dy), d));
    return K;
}

// The source S: three float planes (the glowing colour).
struct Source {
    int w = 0, h = 0;
    std::vector<float> c[3];
    float at(int ch, int x, int y) const { return c[ch][size_t(y) * w + x]; }
};

Source make_source(const ImageBuf& src, const BloomParams& p)
{
    Source s;
    const ROI roi = src.roi();
    s.w = roi.width(), s.h = roi.height();
    for (auto& v : s.c)
        v.resize(size_t(s.w) * s.h);
    const int nch = src.nchannels();
    for (int y = 0; y < s.h; ++y) {
        const float* px = static_cast<const float*>(src.pixeladdr(roi.xbegin, roi.ybegin + y));
        for (int x = 0; x < s.w; ++x, px += nch) {
            double k = 1;
            if (p.threshold >= 0) {  // the excess above T feeds the glow
                double Y = p.luma[0] * px[0] + p.luma[1] * px[1] + p.luma[2] * px[2];
                k = Y > p.threshold ? (Y - p.threshold) / Y : 0.0;
            }
            for (int c = 0; c < 3; ++c)
                s.c[c][size_t(y) * s.w + x] = float(px[c] * k);
        }
    }
    return s;
}

// Where no weight falls (d < 1, or a 1x1 image without its centre) there
// is no glow: the blend then gives the input back.
inline float no_glow(const Source& s, const BloomParams& p, int c, size_t i)
{
    return p.threshold >= 0 ? 0.0f : s.c[c][i];
}

// The definition at one pixel, in double; K = kernel_table(d, center).
void direct_at(const Source& s, double d, const std::vector<float>& K, int x, int y,
               double out[3], double& den)
{
    const int R = int(std::ceil(d)), n = 2 * R + 1;
    double num[3] = {0, 0, 0};
    den = 0;
    for (int yy = std::max(0, y - R); yy <= std::min(s.h - 1, y + R); ++yy) {
        const float* krow = &K[size_t(yy - y + R) * n + R];
        for (int xx = std::max(0, x - R); xx <= std::min(s.w - 1, x + R); ++xx) {
            const double f = krow[xx - x];
            const size_t i = size_t(yy) * s.w + xx;
            den += f;
            num[0] += f * s.c[0][i], num[1] += f * s.c[1][i], num[2] += f * s.c[2][i];
        }
    }
    for (int c = 0; c < 3; ++c)
        out[c] = num[c];
}

void glow_direct(const Source& s, const BloomParams& p, double d, std::vector<float> g[3],
                 int nthreads)
{
    const int R = int(std::ceil(d));
    const std::vector<float> K = kernel_table(d, p.include_center);
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        for (int x = 0; x < s.w; ++x) {
            double n0 = 0, n1 = 0, n2 = 0, dn = 0;
            for (int dy = -R; dy <= R; ++dy) {
                const int yy = int(y) + dy;
                if (yy < 0 || yy >= s.h)
                    continue;
                const float* krow = &K[size_t(dy + R) * (2 * R + 1) + R];
                const int x0 = std::max(-R, -x), x1 = std::min(R, s.w - 1 - x);
                const float* r0 = &s.c[0][size_t(yy) * s.w + x];
                const float* r1 = &s.c[1][size_t(yy) * s.w + x];
                const float* r2 = &s.c[2][size_t(yy) * s.w + x];
                for (int dx = x0; dx <= x1; ++dx) {
                    const double f = krow[dx];
                    dn += f, n0 += f * r0[dx], n1 += f * r1[dx], n2 += f * r2[dx];
                }
            }
            const size_t i = size_t(y) * s.w + x;
            if (dn > 0) {
                g[0][i] = float(n0 / dn), g[1][i] = float(n1 / dn), g[2][i] = float(n2 / dn);
            } else {
                for (int c = 0; c < 3; ++c)
                    g[c][i] = no_glow(s, p, c, i);
            }
        }
    }, coarse(nthreads));
}

// Smallest even n' >= n whose factors are 2, 3 and 5 (KISS FFT's fast radices).
int fft_size(int n)
{
    for (int m = std::max(2, n);; ++m) {
        if (m % 2)
            continue;
        int r = m;
        for (int f : {2, 3, 5})
            while (r % f == 0)
                r /= f;
        if (r == 1)
            return m;
    }
}

// The few brightest pixels, whose share of the glow is summed exactly:
// those above 100x the mean magnitude, within a budget of direct work.
// Float FFT round-off (~1e-7 of the total energy) and a reduced resolution
// both err in proportion to the largest values: without the sun in them,
// they err in proportion to the rest of the scene.
struct Bright {
    std::vector<size_t> index;  // the pixels
    std::vector<uint8_t> mask;  // 1 where a pixel is one of them
};

Bright select_bright(const Source& s, double d, BloomReport* report)
{
    const size_t npix = s.c[0].size();
    std::vector<float> mag(npix);
    double mean = 0;
    for (size_t i = 0; i < npix; ++i) {
        mag[i] = std::max({std::abs(s.c[0][i]), std::abs(s.c[1][i]), std::abs(s.c[2][i])});
        mean += mag[i];
    }
    mean /= double(npix);
    const size_t budget = size_t(std::max(0.0, 4e8 / (3.2 * d * d + 1)));
    std::vector<size_t> bright;
    if (!(mean > 0))
        return {bright, std::vector<uint8_t>(npix, 0)};
    for (size_t i = 0; i < npix; ++i)
        if (mag[i] > 100 * mean)
            bright.push_back(i);
    if (bright.size() > budget) {
        std::nth_element(bright.begin(), bright.begin() + budget, bright.end(),
                         [&](size_t a, size_t b) { return mag[a] > mag[b]; });
        bright.resize(budget);
    }
    Bright b;
    b.mask.assign(npix, 0);
    for (size_t i : bright)
        b.mask[i] = 1;
    b.index = std::move(bright);
    if (report)
        report->splatted = int(b.index.size());
    return b;
}

// num[i*3+c] += f(|p_i - q|) S_c(q) over the bright pixels q, in double.
void add_bright(const Source& s, const std::vector<size_t>& bright, double d, bool center,
                std::vector<double>& num, int nthreads)
{
    if (bright.empty())
        return;
    const int R = int(std::ceil(d)), n = 2 * R + 1;
    const std::vector<float> K = kernel_table(d, center);
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        for (size_t q : bright) {
            const int qx = int(q % s.w), qy = int(q / s.w);
            const int dy = int(y) - qy;
            if (dy < -R || dy > R)
                continue;
            const float* krow = &K[size_t(dy + R) * n + R];
            const double v0 = s.c[0][q], v1 = s.c[1][q], v2 = s.c[2][q];
            double* o = &num[size_t(y) * s.w * 3];
            for (int x = std::max(0, qx - R); x <= std::min(s.w - 1, qx + R); ++x) {
                const double f = krow[x - qx];
                o[x * 3] += f * v0, o[x * 3 + 1] += f * v1, o[x * 3 + 2] += f * v2;
            }
        }
    }, coarse(nthreads));
}

// A 2-D real FFT of M x N (N even) from KISS FFT's 1-D transforms: real
// rows, then complex columns.  (Debian's kiss_fftndr_alloc, 131.1.0,
// returns NULL for ordinary sizes such as 64 x 64.)  Not thread-safe: one
// per thread.
class RealFFT2 {
public:
    RealFFT2(int M, int N)
        : m_M(M), m_N(N), m_NF(N / 2 + 1),
          m_rf(kiss_fftr_alloc(N, 0, nullptr, nullptr)), m_ri(kiss_fftr_alloc(N, 1, nullptr, nullptr)),
          m_cf(kiss_fft_alloc(M, 0, nullptr, nullptr)), m_ci(kiss_fft_alloc(M, 1, nullptr, nullptr)),
          m_a(M), m_b(M)
    {
    }
    ~RealFFT2()
    {
        kiss_fftr_free(m_rf), kiss_fftr_free(m_ri), kiss_fft_free(m_cf), kiss_fft_free(m_ci);
    }
    RealFFT2(const RealFFT2&) = delete;
    RealFFT2& operator=(const RealFFT2&) = delete;
    bool ok() const { return m_rf && m_ri && m_cf && m_ci; }

    // in: M x N reals; out: M x (N/2+1) complex.
    void forward(const float* in, kiss_fft_cpx* out)
    {
        for (int y = 0; y < m_M; ++y)
            kiss_fftr(m_rf, in + size_t(y) * m_N, out + size_t(y) * m_NF);
        columns(out, m_cf);
    }
    // in (overwritten): M x (N/2+1) complex; out: M x N reals, times M N.
    void inverse(kiss_fft_cpx* in, float* out)
    {
        columns(in, m_ci);
        for (int y = 0; y < m_M; ++y)
            kiss_fftri(m_ri, in + size_t(y) * m_NF, out + size_t(y) * m_N);
    }

private:
    void columns(kiss_fft_cpx* data, kiss_fft_cfg cfg)
    {
        for (int x = 0; x < m_NF; ++x) {
            for (int y = 0; y < m_M; ++y)
                m_a[y] = data[size_t(y) * m_NF + x];
            kiss_fft(cfg, m_a.data(), m_b.data());
            for (int y = 0; y < m_M; ++y)
                data[size_t(y) * m_NF + x] = m_b[y];
        }
    }
    int m_M, m_N, m_NF;
    kiss_fftr_cfg m_rf, m_ri;
    kiss_fft_cfg m_cf, m_ci;
    std::vector<kiss_fft_cpx> m_a, m_b;
};

// Each of `planes` (w x h floats) becomes its linear convolution with the
// kernel k(dx, dy), |dx|, |dy| <= R, restricted to the image: zero-padded
// FFTs, one plane per thread.
void fft_convolve(std::vector<std::vector<float>>& planes, int w, int h, int R,
                  const std::function<double(int, int)>& k, int nthreads)
{
    const int M = fft_size(h + R), N = fft_size(w + R), NF = N / 2 + 1;
    std::vector<kiss_fft_cpx> kf(size_t(M) * NF);
    {
        std::vector<float> kt(size_t(M) * N, 0.0f);
        for (int dy = -R; dy <= R; ++dy)
            for (int dx = -R; dx <= R; ++dx)
                kt[size_t((dy + M) % M) * N + (dx + N) % N] = float(k(dx, dy));
        RealFFT2 fft(M, N);
        fft.forward(kt.data(), kf.data());
    }
    const float scale = 1.0f / (float(M) * N);
    parallel_for(int64_t(0), int64_t(planes.size()), [&](int64_t pl) {
        RealFFT2 fft(M, N);
        std::vector<float> t(size_t(M) * N, 0.0f);
        std::vector<float>& plane = planes[pl];
        for (int y = 0; y < h; ++y)
            std::copy(&plane[size_t(y) * w], &plane[size_t(y) * w] + w, &t[size_t(y) * N]);
        std::vector<kiss_fft_cpx> f(size_t(M) * NF);
        fft.forward(t.data(), f.data());
        for (size_t i = 0; i < f.size(); ++i) {
            const kiss_fft_cpx a = f[i], b = kf[i];
            f[i].r = a.r * b.r - a.i * b.i;
            f[i].i = a.r * b.i + a.i * b.r;
        }
        fft.inverse(f.data(), t.data());
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                plane[size_t(y) * w + x] = t[size_t(y) * N + x] * scale;
    }, coarse(nthreads));
}

void glow_fft(const Source& s, const BloomParams& p, double d, std::vector<float> g[3],
              int nthreads, BloomReport* report)
{
    const int R = int(std::ceil(d));
    const size_t npix = size_t(s.w) * s.h;

    const Bright br = select_bright(s, d, report);
    const std::vector<size_t>& bright = br.index;
    const std::vector<uint8_t>& is_bright = br.mask;

    // Planes: the three channels without the bright pixels, and ones (for
    // the weight sums); the kernel's centre left out unless asked for.
    std::vector<std::vector<float>> out(4, std::vector<float>(npix));
    for (size_t i = 0; i < npix; ++i) {
        for (int c = 0; c < 3; ++c)
            out[c][i] = is_bright[i] ? 0.0f : s.c[c][i];
        out[3][i] = 1.0f;
    }
    fft_convolve(out, s.w, s.h, R, [&](int dx, int dy) {
        return (!p.include_center && dx == 0 && dy == 0)
                   ? 0.0 : kernel(std::sqrt(double(dx) * dx + double(dy) * dy), d);
    }, nthreads);

    // The bright pixels' share, exactly.
    if (!bright.empty()) {
        std::vector<double> add(npix * 3, 0.0);
        add_bright(s, bright, d, p.include_center, add, nthreads);
        for (size_t i = 0; i < npix; ++i)
            for (int c = 0; c < 3; ++c)
                out[c][i] = float(out[c][i] + add[i * 3 + c]);
    }
    // Weight sums below the FFT's round-off mean "no neighbour".
    const float tiny = 1e-6f;
    for (size_t i = 0; i < npix; ++i)
        for (int c = 0; c < 3; ++c)
            g[c][i] = out[3][i] > tiny ? out[c][i] / out[3][i] : no_glow(s, p, c, i);
}

// The reduction factor for fast: the kernel radius stays >= 32 cells (at
// factor 1, fast is the FFT itself).
int fast_factor_for(double d) { return std::max(1, int(d / 32)); }

using Points = std::vector<std::pair<int, int>>;

// fast; with `only`, evaluated at those pixels alone (for auto's check):
// the low-resolution sums directly at their cells, no FFT.
void glow_fast(const Source& s, const BloomParams& p, double d, int k, std::vector<float> g[3],
               int nthreads, BloomReport* report, const Points* only = nullptr)
{
    // Cells of k x k, with a margin of one cell all round, so that every
    // pixel splats between two cell centres on each axis.
    const int cw = (s.w + k - 1) / k + 2, chh = (s.h + k - 1) / k + 2;
    const size_t nc = size_t(cw) * chh, npix = size_t(s.w) * s.h;
    const Bright br = select_bright(s, d, report);
    const std::vector<size_t>& bright = br.index;
    const std::vector<uint8_t>& is_bright = br.mask;

    // A pixel's place among the cell centres, (X + 0.5) k - 0.5: splatting
    // and interpolating with the same bilinear weights errs O((k/d)^2).
    auto place = [k](int x, int n, int& X0, double& t) {
        const double f = (x + 0.5) / k - 0.5 + 1;  // + 1: the margin
        X0 = std::clamp(int(std::floor(f)), 0, n - 2);
        t = f - X0;
    };
    std::vector<double> sum(nc * 4, 0.0);  // S (without bright pixels) and 1
    for (int y = 0; y < s.h; ++y) {
        int Y0;
        double ty;
        place(y, chh, Y0, ty);
        const int Y1 = std::min(Y0 + 1, chh - 1);
        for (int x = 0; x < s.w; ++x) {
            int X0;
            double tx;
            place(x, cw, X0, tx);
            const int X1 = std::min(X0 + 1, cw - 1);
            const size_t i = size_t(y) * s.w + x;
            const double v[4] = {is_bright[i] ? 0.0 : s.c[0][i], is_bright[i] ? 0.0 : s.c[1][i],
                                 is_bright[i] ? 0.0 : s.c[2][i], 1.0};
            const size_t cells[4] = {size_t(Y0) * cw + X0, size_t(Y0) * cw + X1,
                                     size_t(Y1) * cw + X0, size_t(Y1) * cw + X1};
            const double wts[4] = {(1 - ty) * (1 - tx), (1 - ty) * tx, ty * (1 - tx), ty * tx};
            for (int j = 0; j < 4; ++j)
                for (int c = 0; c < 4; ++c)
                    sum[cells[j] * 4 + c] += wts[j] * v[c];
        }
    }
    const int Rl = int(std::ceil(d / k)), nl = 2 * Rl + 1;
    std::vector<double> Kl(size_t(nl) * nl);  // the kernel at cell offsets
    for (int dy = -Rl; dy <= Rl; ++dy)
        for (int dx = -Rl; dx <= Rl; ++dx)
            Kl[size_t(dy + Rl) * nl + dx + Rl] = kernel(k * std::sqrt(double(dx) * dx + double(dy) * dy), d);
    auto klow = [&](int dx, int dy) { return Kl[size_t(dy + Rl) * nl + dx + Rl]; };
    std::vector<double> conv(nc * 4);
    if (only) {
        std::vector<uint8_t> done(nc, 0);
        auto cell = [&](int X, int Y) {
            const size_t c = size_t(Y) * cw + X;
            if (done[c])
                return;
            done[c] = 1;
            double n[4] = {0, 0, 0, 0};
            for (int yy = std::max(0, Y - Rl); yy <= std::min(chh - 1, Y + Rl); ++yy)
                for (int xx = std::max(0, X - Rl); xx <= std::min(cw - 1, X + Rl); ++xx) {
                    const double f = klow(xx - X, yy - Y);
                    for (int j = 0; j < 4; ++j)
                        n[j] += f * sum[(size_t(yy) * cw + xx) * 4 + j];
                }
            for (int j = 0; j < 4; ++j)
                conv[c * 4 + j] = n[j];
        };
        for (auto [x, y] : *only) {
            int X0, Y0;
            double tx, ty;
            place(x, cw, X0, tx), place(y, chh, Y0, ty);
            for (int j = 0; j < 4; ++j)
                cell(std::min(X0 + (j & 1), cw - 1), std::min(Y0 + (j >> 1), chh - 1));
        }
    } else {
        // The convolution at low resolution, by FFT (centre included;
        // removed below at full resolution).
        std::vector<std::vector<float>> low(4, std::vector<float>(nc));
        for (size_t i = 0; i < nc; ++i)
            for (int c = 0; c < 4; ++c)
                low[c][i] = float(sum[i * 4 + c]);
        fft_convolve(low, cw, chh, Rl, klow, nthreads);
        for (size_t i = 0; i < nc; ++i)
            for (int c = 0; c < 4; ++c)
                conv[i * 4 + c] = low[c][i];
    }
    std::vector<double> add;
    if (!bright.empty() && !only) {
        add.assign(npix * 3, 0.0);
        add_bright(s, bright, d, p.include_center, add, nthreads);
    } else if (!bright.empty()) {
        add.assign(npix * 3, 0.0);
        for (auto [x, y] : *only)
            for (size_t q : bright) {
                const int dx = x - int(q % s.w), dy = y - int(q / s.w);
                if (!p.include_center && dx == 0 && dy == 0)
                    continue;
                const double f = kernel(std::sqrt(double(dx) * dx + double(dy) * dy), d);
                for (int c = 0; c < 3; ++c)
                    add[(size_t(y) * s.w + x) * 3 + c] += f * s.c[c][q];
            }
    }
    // One pixel's result from the cells around it; the pixel's own term
    // out exactly.
    auto finish = [&](int x, int y) {
        int X0, Y0;
        double tx, ty;
        place(x, cw, X0, tx), place(y, chh, Y0, ty);
        const int X1 = std::min(X0 + 1, cw - 1), Y1 = std::min(Y0 + 1, chh - 1);
        const double* c00 = &conv[(size_t(Y0) * cw + X0) * 4];
        const double* c01 = &conv[(size_t(Y0) * cw + X1) * 4];
        const double* c10 = &conv[(size_t(Y1) * cw + X0) * 4];
        const double* c11 = &conv[(size_t(Y1) * cw + X1) * 4];
        double v[4];
        for (int c = 0; c < 4; ++c)
            v[c] = (1 - ty) * ((1 - tx) * c00[c] + tx * c01[c]) + ty * ((1 - tx) * c10[c] + tx * c11[c]);
        const size_t i = size_t(y) * s.w + x;
        const double dn = v[3] - (p.include_center ? 0.0 : 1.0);
        for (int ch = 0; ch < 3; ++ch) {
            double n = v[ch];
            if (!p.include_center && !is_bright[i])
                n -= s.c[ch][i];
            if (!add.empty())
                n += add[i * 3 + ch];
            g[ch][i] = dn > 1e-9 ? float(n / dn) : no_glow(s, p, ch, i);
        }
    };
    if (only) {
        for (auto [x, y] : *only)
            finish(x, y);
        return;
    }
    parallel_for(int64_t(0), int64_t(s.h), [&](int64_t y) {
        for (int x = 0; x < s.w; ++x)
            finish(x, int(y));
    }, coarse(nthreads));
}

// Largest error of the result over sampled pixels, relative to the mean
// luminance: |glow - direct| times the weight, with which the glow enters.
// Where auto checks: a stratified 12x8 grid, the corners, and rings around
// the brightest pixel.
Points check_points(const Source& s, double d)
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
    const std::vector<float> K = kernel_table(d, p.include_center);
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
                  const BloomParams& p, bool blend)
{
    ImageSpec spec = src.spec();
    spec.set_format(TypeFloat);
    ImageBuf out(spec);
    const ROI roi = src.roi();
    const int nch = src.nchannels();
    const double w = p.weight;
    for (int y = 0; y < s.h; ++y) {
        const float* in = static_cast<const float*>(src.pixeladdr(roi.xbegin, roi.ybegin + y));
        float* o = static_cast<float*>(out.pixeladdr(roi.xbegin, roi.ybegin + y));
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
    }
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
            // fast, checked against the definition at sampled pixels (fast
            // evaluated there alone), else fft.
            const int k = fast_factor_for(d);
            if (k >= 2) {
                const Points pts = check_points(s, d);
                glow_fast(s, p, d, k, g, nthreads, &rep, &pts);
                rep.checked_error = sampled_error(s, p, d, g, pts);
                if (rep.checked_error <= p.tolerance) {
                    glow_fast(s, p, d, k, g, nthreads, &rep);
                    rep.used = BloomMethod::Fast;
                    rep.factor = k;
                    if (report)
                        *report = rep;
                    return true;
                }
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
    Source s = make_source(src, p);
    std::vector<float> g[3];
    compute_glow(s, p, method, nthreads, report, fast_factor, g);
    return write_result(glow, src, s, g, p, false);
}

bool bloom(ImageBuf& dst, const ImageBuf& src, const BloomParams& p, int nthreads,
           BloomReport* report)
{
    if (src.nchannels() < 3 || src.spec().format != TypeFloat) {
        dst.errorfmt("bloom needs a float image with 3 colour channels");
        return false;
    }
    Source s = make_source(src, p);
    std::vector<float> g[3];
    compute_glow(s, p, p.method, nthreads, report, 0, g);
    return write_result(dst, src, s, g, p, true);
}

}  // namespace hdrfilm
