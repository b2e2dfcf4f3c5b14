// Private to lib/bloom/: what hdrbloom's methods share.  The glow is pbrt's
// (1 - r/d)^4 filter, normalised by the weights inside the image (see
// bloom.h).  Three ways to the same sum, a chooser, and the blend:
//   direct.cpp -- the definition, O(N d^2), the reference; and the few
//                 bright pixels that fft and fast sum the same way;
//   fft.cpp    -- the numerators by FFT convolution (KISS FFT in double),
//                 the weight sums exactly by a summed-area table;
//   fast.cpp   -- the sums at a resolution reduced by k (the kernel is
//                 smooth and wide), splatted and interpolated with Keys'
//                 cubic, each pixel's own share, the near field of bright
//                 pixels and the weight sums exact;
//   auto.cpp   -- direct where cheap, else fast checked against direct on
//                 sampled pixels, else fft;
//   bloom.cpp  -- the source S, the blend and the public functions.
#pragma once

#include "hdrfilm/bloom.h"
#include "hdrfilm/parallel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace hdrfilm {

// Hidden: private to libhdrfilm, so not exported, and calls within a file
// may be inlined as if the functions were static.
namespace [[gnu::visibility("hidden")]] bloom_pvt {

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

// Float planes kept from one frame of a stream to the next (its frames
// are mostly of one size): the allocator gives planes of this size back to
// the system when freed, and a fresh plane faults its pages in one by one
// (over bench/shot's 24 frames, 130 000 of hdrbloom's 400 000 minor
// faults).  take_plane gives a plane of n values (their contents
// unspecified), a kept one where one is large enough; keep_plane keeps it
// (the six largest: S and the glow) for the next frame.
std::vector<float> take_plane(size_t n);
void keep_plane(std::vector<float>&& v);

// The source S: three float planes (the glowing colour).
struct Source {
    int w = 0, h = 0;
    std::vector<float> c[3];
    float at(int ch, int x, int y) const { return c[ch][size_t(y) * w + x]; }
};

/// A pixel's magnitude, its largest |channel|: what "bright" means when
/// choosing the pixels summed exactly, fast's near-field sources and the
/// blocks' brightest pixels auto checks.  For float (S, the glow) and
/// double (fast's cells).
template <class T> inline T magnitude(T r, T g, T b)
{
    return std::max(std::max(std::abs(r), std::abs(g)), std::abs(b));
}
inline float magnitude(const Source& s, size_t i)
{
    return magnitude(s.c[0][i], s.c[1][i], s.c[2][i]);
}

/// Relative luminance Y = luma . (r, g, b), in float like the weights: what
/// the threshold compares and what the tolerance is relative to (its mean).
inline float luminance(const float luma[3], float r, float g, float b)
{
    return luma[0] * r + luma[1] * g + luma[2] * b;
}

/// o_c[x] += t[x] v_c for x in [x0, x1], c = 0, 1, 2: one kernel row
/// scattered from a source into three planes (the near field, the bright
/// pixels).  The planes and the row never overlap: restrict lets the
/// compiler vectorise the loop without checks.
inline void add_row3(float* __restrict o0, float* __restrict o1, float* __restrict o2,
                     const float* __restrict t, float v0, float v1, float v2, int x0, int x1)
{
    for (int x = x0; x <= x1; ++x) {
        const float f = t[x];
        o0[x] += f * v0, o1[x] += f * v1, o2[x] += f * v2;
    }
}

/// The cost model: kernel taps (multiply-adds) of direct sums at `pixels`
/// pixels, 3.2 d^2 each (the disc's pi d^2, its chords rounded out to whole
/// pixels).
inline double direct_cost(double pixels, double d) { return pixels * 3.2 * d * d; }

// Where no weight falls (d < 1, or a 1x1 image without its centre) there
// is no glow: the blend then gives the input back.
inline float no_glow(const Source& s, const BloomParams& p, int c, size_t i)
{
    return p.threshold >= 0 ? 0.0f : s.c[c][i];
}

// ---- direct.cpp ----------------------------------------------------------

// The definition at one pixel, in double: the weighted sums `out` and the
// weight sum `den`, over the disc.
void direct_at(const Source& s, double d, const KernelTable& K, int x, int y, double out[3],
               double& den);

// direct: the glow by its definition at every pixel.
void glow_direct(const Source& s, const BloomParams& p, double d, std::vector<float> g[3],
                 int nthreads);

// The few brightest pixels, whose share of the glow is summed exactly.
struct Bright {
    std::vector<size_t> index;  // the pixels
    std::vector<uint8_t> mask;  // 1 where a pixel is one of them
};
Bright select_bright(const Source& s, double d, double times, int nthreads, BloomReport& report);

// S at the bright pixels, three values each.
std::vector<float> bright_values(const Source& s, const std::vector<size_t>& bright);

// num[c][i] += f(|p_i - q|) S_c(q) over the bright pixels q of a w x h
// image, `values` their S (bright_values).
void add_bright(int w, int h, const std::vector<size_t>& bright, const std::vector<float>& values,
                double d, const KernelTable& K, std::vector<float> num[3], int nthreads);

// ---- fft.cpp -------------------------------------------------------------

// Row y of plane a: load fills row[0, w) (row has room for the padding and
// is zero beyond w); store takes the row's result.  Called from several
// threads at once, for different rows; every row of a plane is loaded
// before any is stored, so a plane may be overwritten by its result.
using RowLoad = std::function<void(int a, int y, double* row)>;
using RowStore = std::function<void(int a, int y, const double* row)>;

// Each of `planes` planes (w x h reals) becomes its linear convolution with
// the even kernel k(dx, dy), |dx| <= Rx, |dy| <= Ry, restricted to the image.
void fft_convolve(int planes, int w, int h, int Rx, int Ry, const std::function<double(int, int)>& k,
                  const RowLoad& load, const RowStore& store, int nthreads);
// The same for planes in memory, overwritten.
void fft_convolve(std::vector<std::vector<double>>& planes, int w, int h, int Rx, int Ry,
                  const std::function<double(int, int)>& k, int nthreads);
// The bytes fft_convolve allocates (at most), whatever the number of planes.
double fft_memory(int w, int h, int Rx, int Ry);

// fft: the numerators by FFT in double, the weight sums exactly.  S's
// planes become the glow's (moved into g); S keeps its size.
void glow_fft(Source& s, const BloomParams& p, double d, std::vector<float> g[3], int nthreads,
              BloomReport& report);

// ---- fast.cpp ------------------------------------------------------------

// The reduction factor fast uses at radius d for p's tolerance and weight
// (1: fast would be fft).
int fast_factor_for(double d, const BloomParams& p);

// fast: the sums at a resolution reduced by k >= 2, into g (allocated,
// zero).
void glow_fast(const Source& s, const BloomParams& p, double d, int k, std::vector<float> g[3],
               int nthreads, BloomReport& report);

// ---- auto.cpp ------------------------------------------------------------

// auto: direct where cheap, else fast if its sampled check passes, else
// fft; `report` says which, and fast's checked error.
// g is allocated (zero); fft takes S's planes (as glow_fft).  Without
// `fft_allowed` (over --max-memory), report.used = FFT says fft was needed
// and g is not the glow.
void glow_auto(Source& s, const BloomParams& p, double d, std::vector<float> g[3], int nthreads,
               BloomReport& report, bool fft_allowed = true);

}  // namespace bloom_pvt
}  // namespace hdrfilm
