// pbrt's ImageFilm (pbrt-v1/v2 film/image.cpp): AddSample's footprint and
// filter-table lookup, GetSampleExtent, WriteImage's normalisation, clamp
// and alpha; the stable normalisation of negative-lobed filters (film.h,
// Film::image).  See film.h.
#include "hdrfilm/channels.h"
#include "hdrfilm/film.h"
#include "hdrfilm/memory.h"
#include "hdrfilm/parallel.h"

#include <OpenImageIO/simd.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <climits>
#include <limits>
#include <numeric>
#include <type_traits>
#include <thread>

#include <sys/mman.h>
#include <unistd.h>

namespace hdrfilm {

using namespace OIIO;

// The binomial kernels of radius 1 (1 2 1) and 2 (1 4 6 4 1), centred in 5.
static constexpr double kBinomial[2][5] = {{0, 1, 2, 1, 0}, {1, 4, 6, 4, 1}};

// The median of 9 values (reordered): A. W. Paeth's median-of-9 exchange
// network (Graphics Gems, 1990, "Median finding on a 3 x 3 grid"), each
// exchange a min and a max, so that it runs without branches.
static inline double median9(double* p)
{
    auto x = [p](int a, int b) {
        const double lo = std::min(p[a], p[b]), hi = std::max(p[a], p[b]);
        p[a] = lo, p[b] = hi;
    };
    x(1, 2), x(4, 5), x(7, 8), x(0, 1), x(3, 4), x(6, 7), x(1, 2), x(4, 5), x(7, 8);
    x(0, 3), x(5, 8), x(4, 7), x(3, 6), x(1, 4), x(2, 5), x(4, 7), x(4, 2), x(6, 4), x(4, 2);
    return p[4];
}

// std::max, std::min and std::clamp of doubles, value for value (NaN and
// the sign of zero included: std::max(a, b) is a < b ? b : a, which is
// SSE2's MAXSD with the operands swapped, and likewise MINSD), but without
// branches.  GCC compiles the std:: ones to compare-and-branch here, which
// mispredicts wherever the values fall on either side at random: the
// clamp of pixels that negative lobes take below 0 (about one miss a pixel
// at 1 spp), and the blends and bands of treated pixels.
static inline double max_of(double a, double b)
{
#if defined(__SSE2__)
    return _mm_cvtsd_f64(_mm_max_sd(_mm_set_sd(b), _mm_set_sd(a)));
#else
    return std::max(a, b);
#endif
}
static inline double min_of(double a, double b)
{
#if defined(__SSE2__)
    return _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(b), _mm_set_sd(a)));
#else
    return std::min(a, b);
#endif
}
// std::clamp(v, lo, hi) is v < lo ? lo : hi < v ? hi : v: min(max(v, lo), hi).
static inline double clamp_of(double v, double lo, double hi)
{
    return min_of(max_of(v, lo), hi);
}
static inline double clamp01(double v)
{
    return clamp_of(v, 0.0, 1.0);
}

// Sorts v[0 .. N) (N a power of two) by Batcher's merge exchange (K. E.
// Batcher, "Sorting networks and their applications", 1968; Knuth, TAOCP
// vol. 3, 5.2.2, Algorithm M): which pairs are compared does not depend on
// the values, and each exchange is a min and a max, so it runs without the
// mispredicted branches of an insertion sort (which took more time for
// the rare 5 x 5 medians than the 3 x 3 ones took in all).
template <int N>
static void batcher_sort(double* v)
{
    // The network's exchanges, listed once (the loops of Algorithm M).
    static const std::vector<std::pair<int, int>> pairs = [] {
        std::vector<std::pair<int, int>> e;
        for (int p = 1; p < N; p <<= 1)
            for (int k = p; k >= 1; k >>= 1)
                for (int j = k % p; j + k < N; j += 2 * k)
                    for (int i = 0; i < std::min(k, N - j - k); ++i)
                        if ((i + j) / (2 * p) == (i + j + k) / (2 * p))
                            e.emplace_back(i + j, i + j + k);
        return e;
    }();
    for (const auto& [a, b] : pairs) {
        const double x = v[a], y = v[b];
        v[a] = min_of(x, y), v[b] = max_of(x, y);
    }
}

bool Film::init(const FilmParams& p, const Filter& f, int nch, int alpha, std::string& err)
{
    if (p.xres < 1 || p.yres < 1 || nch < 1 || nch > 16) {
        err = "invalid film size or channel count";
        return false;
    }
    for (int i = 0; i < 2; ++i)
        if (!(p.crop[2 * i] >= 0 && p.crop[2 * i] < p.crop[2 * i + 1] && p.crop[2 * i + 1] <= 1)) {
            err = "--crop: need 0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1";
            return false;
        }
    m_p = p;
    m_f = &f;
    m_nch = nch;
    m_alpha = alpha;
    m_data.assign(size_t(nch), 0);
    m_premultiplied = false;
    // pbrt: xPixelStart = Ceil2Int(xResolution * cropWindow[0]),
    // xPixelCount = max(1, Ceil2Int(xResolution * cropWindow[1]) - xPixelStart).
    m_x0 = int(std::ceil(p.xres * p.crop[0]));
    m_nx = std::max(1, int(std::ceil(p.xres * p.crop[1])) - m_x0);
    m_y0 = int(std::ceil(p.yres * p.crop[2]));
    m_ny = std::max(1, int(std::ceil(p.yres * p.crop[3])) - m_y0);
    m_xw = float(f.xwidth()), m_yw = float(f.ywidth());
    m_peak = std::max(1e-30, std::abs(f.eval(0, 0)));
    const int N = p.table;
    if (N > 0) {
        m_table.resize(size_t(N) * N);
        for (int y = 0; y < N; ++y)
            for (int x = 0; x < N; ++x)
                m_table[size_t(y) * N + x] = float(f.eval((x + 0.5) * m_xw / N, (y + 0.5) * m_yw / N));
    }
    // pbrt's sums, whatever the normalisation: the stable one is made from
    // them in make_image, where a filter has negative values to cancel.
    m_stable = p.normalize == Normalize::Stable && has_negative_lobes(f, N);
    m_ps = nch + 1;
    // In blocks of rows, so that take_image() gives each back once converted.
    const int nblocks = (m_ny + kBlockRows - 1) / kBlockRows;
    m_acc.assign(nblocks, {});
    for (int b = 0; b < nblocks; ++b)
        m_acc[b].assign(size_t(m_nx) * std::min(kBlockRows, m_ny - b * kBlockRows) * m_ps, 0.0f);
    m_samples = m_outside = m_nonfinite = 0;
    m_grid_w = m_grid_h = 0;
    release_batch();
    return true;
}

bool Film::has_negative_lobes(const Filter& f, int table)
{
    // The filters are separable, f(x, y) = f(x) f(y), positive at 0: the
    // 2-D filter has negative values where either axis has.  Looked at
    // where the table samples it, or densely (exact evaluation).
    const int n = table > 0 ? table : 4096;
    for (int i = 0; i < n; ++i) {
        const double u = table > 0 ? (i + 0.5) / n : double(i) / (n - 1);
        if (f.fx(u * f.xwidth()) < 0 || f.fy(u * f.ywidth()) < 0)
            return true;
    }
    return false;
}

// Gives the whole pages of [p, p + bytes) back to the system (their
// contents read as 0 afterwards).  The tools keep the heap's freed memory
// for the next frame (Tool::Tool: buffers up to 32 MiB come from the heap,
// and the heap is not trimmed), which suits a stream's frame buffers but
// not the film's blocks: take_image frees each block as it is converted so
// that the film and its image are never both whole, and a block merely
// freed would stay resident.  Only the pages inside the block are dropped
// (glibc keeps its chunk headers outside them), as malloc_trim drops the
// free pages of a heap, without walking the heap.
static void drop_pages(const void* p, size_t bytes)
{
    static const uintptr_t page = uintptr_t(sysconf(_SC_PAGESIZE));
    const uintptr_t a = (uintptr_t(p) + page - 1) & ~(page - 1), b = (uintptr_t(p) + bytes) & ~(page - 1);
    if (b > a)
        madvise(reinterpret_cast<void*>(a), b - a, MADV_DONTNEED);
}

void Film::release_batch()
{
    std::vector<size_t>().swap(m_hist);
    m_keys.reset();
    m_keys_size = 0;
    m_sorted.reset();
    m_sorted_size = 0;
}

SampleExtent Film::sample_extent() const
{
    // pbrt-v2's corrected GetSampleExtent.
    return {int(std::floor(m_x0 + 0.5 - m_xw)), int(std::ceil(m_x0 + 0.5 + m_nx + m_xw)),
            int(std::floor(m_y0 + 0.5 - m_yw)), int(std::ceil(m_y0 + 0.5 + m_ny + m_yw))};
}

// ceil(a) and floor(a) for finite a, with a first clamped to [lo - 1,
// hi + 1]: the same footprint once clipped to [lo, hi] (ceil and floor are
// monotonic), and no int overflow for positions far outside; without libm's
// calls, which x86-64's baseline has no instruction for.
static inline int ceil_within(double a, int lo, int hi)
{
    a = std::clamp(a, lo - 1.0, hi + 1.0);
    const int i = int(a);  // towards 0
    return i + (a > i);
}
static inline int floor_within(double a, int lo, int hi)
{
    a = std::clamp(a, lo - 1.0, hi + 1.0);
    const int i = int(a);
    return i - (a < i);
}

// pbrt's AddSample for a band of the film: each pixel of the footprint adds
// w L per channel and w.
template<int NCH>
size_t Film::add_band(const float* rec, size_t n, int xb0, int xb1, int yb0, int yb1, bool validate)
{
    const int nch = NCH > 0 ? NCH : m_nch;
    // A pixel's sums: ps floats apart.
    const int stride = nch + 2, ps = nch + 1;
    const int N = m_p.table;
    const float fx_scale = N > 0 ? N / m_xw : 0, fy_scale = N > 0 ? N / m_yw : 0;
    const int fx_max = 2 * int(std::ceil(m_xw)) + 2;
    std::vector<float> wx(fx_max);
    std::vector<int> ifx(fx_max);
    const int xend = m_x0 + m_nx - 1, yend = m_y0 + m_ny - 1;
    size_t skipped = 0;
    for (size_t s = 0; s < n; ++s, rec += stride) {
        const float sx = rec[0], sy = rec[1];
        if (validate) {  // add_samples validates its records while binning
            bool finite = std::isfinite(sx) && std::isfinite(sy);
            for (int c = 0; c < nch && finite; ++c)
                finite = std::isfinite(rec[2 + c]);
            if (!finite) {
                ++skipped;
                continue;
            }
        }
        // pbrt: dimage = image - 0.5; x0 = Ceil(d - w), x1 = Floor(d + w),
        // clipped to the film.
        const float dx = sx - 0.5f, dy = sy - 0.5f;
        const int x0 = std::max(ceil_within(double(dx) - m_xw, m_x0, xend), std::max(m_x0, xb0));
        const int x1 = std::min(floor_within(double(dx) + m_xw, m_x0, xend), std::min(xend, xb1 - 1));
        const int y0 = std::max(ceil_within(double(dy) - m_yw, m_y0, yend), std::max(m_y0, yb0));
        const int y1 = std::min(floor_within(double(dy) + m_yw, m_y0, yend), std::min(yend, yb1 - 1));
        if (x1 < x0)
            continue;
        if (y1 < y0)
            continue;  // another band's rows
        const float* L = rec + 2;
        if (N > 0) {
            for (int x = x0; x <= x1; ++x)
                ifx[x - x0] = std::min(int(std::abs((x - dx) * fx_scale)), N - 1);
        } else {
            for (int x = x0; x <= x1; ++x)
                wx[x - x0] = float(m_f->fx(x - dx));
        }
        if constexpr (NCH == 3) {
            // R, G, B and the weight are one 4-wide vector per pixel.
            const simd::vfloat4 v(L[0], L[1], L[2], 1.0f);
            auto add = [&](float* px, float w) {
                simd::vfloat4 a(px);
                a += simd::vfloat4(w) * v;
                a.store(px);
            };
            for (int y = y0; y <= y1; ++y) {
                float* px = acc_row(y - m_y0) + size_t(x0 - m_x0) * ps;
                if (N > 0) {
                    const float* trow = &m_table[size_t(std::min(int(std::abs((y - dy) * fy_scale)), N - 1)) * N];
                    for (int x = x0; x <= x1; ++x, px += ps)
                        add(px, trow[ifx[x - x0]]);
                } else {
                    const float fyv = float(m_f->fy(y - dy));
                    for (int x = x0; x <= x1; ++x, px += ps)
                        add(px, wx[x - x0] * fyv);
                }
            }
            continue;
        }
        for (int y = y0; y <= y1; ++y) {
            float* px = acc_row(y - m_y0) + size_t(x0 - m_x0) * ps;
            auto add = [&](float* p, float w) {
                for (int c = 0; c < nch; ++c)
                    p[c] += w * L[c];
                p[nch] += w;
            };
            if (N > 0) {
                const float* trow = &m_table[size_t(std::min(int(std::abs((y - dy) * fy_scale)), N - 1)) * N];
                for (int x = x0; x <= x1; ++x, px += ps)
                    add(px, trow[ifx[x - x0]]);
            } else {
                const float fyv = float(m_f->fy(y - dy));
                for (int x = x0; x <= x1; ++x, px += ps)
                    add(px, wx[x - x0] * fyv);
            }
        }
    }
    return skipped;
}

size_t Film::add_records(const float* rec, size_t n, int xb0, int xb1, int yb0, int yb1, bool validate)
{
    // 3 and 4 channels unrolled; any count otherwise.
    switch (m_nch) {
    case 3: return add_band<3>(rec, n, xb0, xb1, yb0, yb1, validate);
    case 4: return add_band<4>(rec, n, xb0, xb1, yb0, yb1, validate);
    default: return add_band<0>(rec, n, xb0, xb1, yb0, yb1, validate);
    }
}

int Film::bands(int nthreads) const
{
    const int n = nthreads > 0 ? nthreads : int(std::max(1u, std::thread::hardware_concurrency()));
    return std::clamp(n, 1, std::max(1, m_ny));
}

size_t Film::batch_records() const
{
    // 2 (nch + 2) floats a record (the batch as read, and sorted by tile)
    // against (nch + 1) floats a pixel of pbrt's sums: 1/16 of the film, at
    // least 2^18 records (below that a batch adds too few samples to a tile
    // for binning to pay: measured, docs/samples.md), at most 2^20.
    const double px = double(m_nx) * m_ny;
    const double n = px * (m_nch + 1) / (16.0 * 2 * (m_nch + 2));
    return size_t(std::clamp(n, double(1 << 18), double(1 << 20)));
}

void Film::add_samples(const float* records, size_t n, int nthreads)
{
    if (n > 0)
        m_grid_w = -1;  // not (only) an image's grid
    int nb = bands(nthreads);
    const int stride = m_nch + 2;
    // Binning: samples in random order make nearly every one a cache miss
    // in the accumulation buffer, so a batch is first sorted by 32 x 32
    // pixel tiles, skipping and counting what cannot contribute; each band
    // then reads only the tile rows that can reach it.  The sort is a
    // stable counting sort done in parallel: each part of the batch counts
    // its records per tile, then writes them after those of the earlier
    // parts (so each tile holds its records in stream order, whatever the
    // thread count: deterministic).
    const int T = 32, ntx = (m_nx + T - 1) / T, nty = (m_ny + T - 1) / T;
    const size_t ntiles = size_t(ntx) * nty;
    const double xend = m_x0 + m_nx - 1, yend = m_y0 + m_ny - 1;
    const double xw = m_xw, yw = m_yw;
    const int nch = m_nch;
    // The record's tile, or -1 (NaN/Inf, or its footprint misses the film;
    // bad: 1 for NaN/Inf, 2 for outside).  pbrt's footprint starts at
    // ceil(d - w) and ends at floor(d + w): for the integers x0 and xend,
    // ceil(d - w) > xend is d - w > xend, and floor(d + w) < x0 is d + w < x0.
    auto key = [&](const float* r, int& bad) -> int64_t {
        bool finite = std::isfinite(r[0]) && std::isfinite(r[1]);
        for (int c = 0; c < nch && finite; ++c)
            finite = std::isfinite(r[2 + c]);
        if (!finite) {
            bad = 1;
            return -1;
        }
        const double dx = double(r[0]) - 0.5, dy = double(r[1]) - 0.5;
        if (dx - xw > xend || dx + xw < m_x0 || dy - yw > yend || dy + yw < m_y0) {
            bad = 2;
            return -1;
        }
        const int tx = std::clamp(int(std::clamp(dx, double(m_x0), xend)) - m_x0, 0, m_nx - 1) / T;
        const int ty = std::clamp(int(std::clamp(dy, double(m_y0), yend)) - m_y0, 0, m_ny - 1) / T;
        return int64_t(ty) * ntx + tx;
    };
    const int parts = n < 8192 ? 1 : nb;
    m_hist.assign(size_t(parts) * ntiles, 0);
    if (m_keys_size < n) {
        m_keys.reset(new uint32_t[n]);
        m_keys_size = n;
    }
    uint32_t* const keys = m_keys.get();
    std::vector<int64_t> nonfinite(parts, 0), outside(parts, 0);
    auto part = [&](int p, size_t& b, size_t& e) {
        b = n * size_t(p) / size_t(parts), e = n * size_t(p + 1) / size_t(parts);
    };
    parallel_for(int64_t(0), int64_t(parts), [&](int64_t p) {
        size_t b, e;
        part(int(p), b, e);
        size_t* hist = &m_hist[size_t(p) * ntiles];
        int64_t bad = 0, out = 0;
        for (size_t i = b; i < e; ++i) {
            int why = 0;
            const int64_t k = key(records + i * stride, why);
            keys[i] = k >= 0 ? uint32_t(k) : UINT32_MAX;
            if (k >= 0)
                ++hist[k];
            else
                (why == 1 ? bad : out)++;
        }
        nonfinite[size_t(p)] = bad, outside[size_t(p)] = out;
    }, coarse(parts));
    for (int p = 0; p < parts; ++p)
        m_nonfinite += nonfinite[size_t(p)], m_outside += outside[size_t(p)];
    // start[t]: the first of tile t's records; each part's counts become
    // where its records of that tile go.
    std::vector<size_t> start(ntiles + 1, 0), column(size_t(ntx), 0);
    size_t at = 0;
    for (size_t t = 0; t < ntiles; ++t) {
        start[t] = at;
        for (int p = 0; p < parts; ++p) {
            size_t& h = m_hist[size_t(p) * ntiles + t];
            const size_t c = h;
            h = at;
            at += c;
        }
        column[t % size_t(ntx)] += at - start[t];
    }
    start[ntiles] = at;
    const size_t kept = at;
    if (m_sorted_size < kept * stride) {
        m_sorted.reset(new float[kept * stride]);
        m_sorted_size = kept * stride;
    }
    float* const sorted = m_sorted.get();
    parallel_for(int64_t(0), int64_t(parts), [&](int64_t p) {
        size_t b, e;
        part(int(p), b, e);
        size_t* next = &m_hist[size_t(p) * ntiles];
        for (size_t i = b; i < e; ++i) {
            const float* r = records + i * stride;
            const uint32_t k = keys[i];
            if (k == UINT32_MAX)
                continue;
            float* const d = sorted + next[k]++ * stride;
            if (stride == 5) {  // RGB: a fixed copy, not a call to memmove
                for (int c = 0; c < 5; ++c)
                    d[c] = r[c];
            } else {
                std::copy(r, r + stride, d);
            }
        }
    }, coarse(parts));
    // The splat, by bands of tile columns holding about equal shares of
    // the batch's records (a batch in scanline order covers a few rows:
    // bands of rows would leave all but one thread idle).  Each band adds
    // to its own columns only, every record that can reach them.
    nb = std::min(kept < 4096 ? 1 : nb, ntx);
    std::vector<int> cut(size_t(nb) + 1, ntx);
    cut[0] = 0;
    for (int b = 1, tx = 0; b < nb; ++b) {
        // The first tile column after at least b / nb of the records; each
        // band one column at least.
        size_t sum = 0;
        for (tx = 0; tx < ntx && sum < kept * size_t(b) / size_t(nb); ++tx)
            sum += column[size_t(tx)];
        cut[size_t(b)] = std::clamp(tx, cut[size_t(b) - 1] + 1, ntx - (nb - b));
    }
    parallel_for(int64_t(0), int64_t(nb), [&](int64_t b) {
        const int xb0 = m_x0 + cut[size_t(b)] * T, xb1 = m_x0 + std::min(cut[size_t(b) + 1] * T, m_nx);
        // Tile columns whose records can reach columns [xb0, xb1).
        const int t0 = std::clamp(int(std::floor((xb0 - m_xw - 1 - m_x0) / T)), 0, ntx - 1);
        const int t1 = std::clamp(int(std::floor((xb1 + m_xw + 1 - m_x0) / T)), 0, ntx - 1);
        for (int ty = 0; ty < nty; ++ty) {
            const size_t s0 = start[size_t(ty) * ntx + t0], s1 = start[size_t(ty) * ntx + t1 + 1];
            if (s1 > s0)
                add_records(sorted + s0 * stride, s1 - s0, xb0, xb1, m_y0, m_y0 + m_ny, false);
        }
    }, coarse(nb));
    m_samples += int64_t(n);
}

void Film::add_image(const float* pixels, int w, int h, double sx, double sy, int nthreads)
{
    // The film's only input a grid of samples: make_image knows each
    // pixel's weights from the grid alone.
    if (m_samples == 0 && m_grid_w == 0)
        m_grid_w = w, m_grid_h = h, m_grid_sx = sx, m_grid_sy = sy;
    else
        m_grid_w = -1;
    int nb = bands(nthreads);
    // Input rows j whose footprint can reach band b's rows [yb0, yb1): sample
    // y is (j + 0.5) sy, footprint within +-yw of y - 0.5.
    auto rows = [&](int64_t b, int& yb0, int& yb1, int& j0, int& j1) {
        yb0 = m_y0 + int(int64_t(m_ny) * b / nb), yb1 = m_y0 + int(int64_t(m_ny) * (b + 1) / nb);
        j0 = std::max(0, int(std::floor((yb0 + 0.5 - m_yw) / sy - 0.5)) - 1);
        j1 = std::min(h - 1, int(std::ceil((yb1 - 0.5 + m_yw) / sy - 0.5)) + 1);
    };
    // Pixels add_band skipped (NaN/Inf), each counted by the first band that
    // reads its row; any at all: not the whole grid.
    std::vector<int64_t> skipped(size_t(nb), 0);
    parallel_for(int64_t(0), int64_t(nb), [&](int64_t b) {
        int yb0, yb1, j0, j1, q0, q1, qj0, prev = -1;  // prev: the band before's last row
        rows(b, yb0, yb1, j0, j1);
        if (b > 0)
            rows(b - 1, q0, q1, qj0, prev);
        std::vector<float> row(size_t(w) * (m_nch + 2));
        for (int j = j0; j <= j1; ++j) {
            const float* px = pixels + size_t(j) * w * m_nch;
            float* r = row.data();
            for (int i = 0; i < w; ++i, px += m_nch, r += m_nch + 2) {
                r[0] = float((i + 0.5) * sx), r[1] = float((j + 0.5) * sy);
                std::copy(px, px + m_nch, r + 2);
            }
            const size_t bad = add_records(row.data(), size_t(w), m_x0, m_x0 + m_nx, yb0, yb1, true);
            if (j > prev)
                skipped[size_t(b)] += int64_t(bad);
        }
    }, coarse(nb));
    // Rows no band reads (beyond a crop window's reach) are counted here,
    // as add_samples counts every non-finite record.
    int a0, a1, first, last, unused;
    rows(0, a0, a1, first, unused);
    rows(nb - 1, a0, a1, unused, last);
    for (int j = 0; j < h; ++j) {
        if (j >= first && j <= last)
            continue;
        const float* px = pixels + size_t(j) * w * m_nch;
        for (int i = 0; i < w; ++i, px += m_nch)
            skipped[0] += std::any_of(px, px + m_nch, [](float v) { return !std::isfinite(v); });
    }
    m_samples += int64_t(w) * h;
    const int64_t bad = std::accumulate(skipped.begin(), skipped.end(), int64_t(0));
    m_nonfinite += bad;
    if (bad > 0)
        m_grid_w = -1;
}

void Film::add_image(const ImageBuf& src, int nthreads)
{
    const ImageSpec& s = src.spec();
    add_image(static_cast<const float*>(src.localpixels()), s.width, s.height,
              double(m_p.xres) / s.width, double(m_p.yres) / s.height, nthreads);
}

ImageBuf Film::image(const std::vector<std::string>& names, int64_t* zero_weight, int64_t* stabilized,
                     int nthreads) const
{
    return make_image(names, zero_weight, stabilized, nullptr, nthreads);
}

ImageBuf Film::take_image(const std::vector<std::string>& names, int64_t* zero_weight, int64_t* stabilized,
                          int nthreads)
{
    if (m_keys)
        drop_pages(m_keys.get(), m_keys_size * sizeof(uint32_t));
    if (m_sorted)
        drop_pages(m_sorted.get(), m_sorted_size * sizeof(float));
    release_batch();
    return make_image(names, zero_weight, stabilized, &m_acc, nthreads);
}

ImageBuf Film::make_image(const std::vector<std::string>& names, int64_t* zero_weight, int64_t* stabilized,
                          std::vector<std::vector<float>>* give_back, int nthreads) const
{
    const bool take = give_back != nullptr;
    ImageSpec spec(m_nx, m_ny, m_nch, TypeFloat);
    spec.x = m_x0, spec.y = m_y0;
    spec.full_x = 0, spec.full_y = 0, spec.full_width = m_p.xres, spec.full_height = m_p.yres;
    spec.channelnames = names;
    spec.alpha_channel = m_alpha;
    ImageBuf img(spec, InitializePixels::No);  // every pixel written below, its pages as rows are
    const int ps = m_ps, nx = m_nx, ny = m_ny, nch = m_nch;
    const double kappa = m_p.kappa, min_weight = kMinWeight * m_peak;
    // The stable normalisation reads the two rows either side of the one
    // it converts: a block is given back once no later row needs it.
    const int reach = m_stable ? 2 : 0;
    auto smooth = [kappa](double r) {  // 0 at r >= kappa, 1 at r <= kappa / 2
        const double u = clamp01((kappa - r) / (0.5 * kappa));
        return u * u * (3 - 2 * u);
    };
    // Image mode (the film's only input one image's grid of samples): each
    // pixel's own conditioning, c = |sum w| / sum |w|, the measure,
    // known from the grid alone.  The filters are separable and the grid a
    // product, so c is the product of its column's and its row's, each a
    // 1-D sum over the input pixels within the radius, with the film's own
    // weights (its table's, or exact).  A pixel whose weights do not cancel
    // (c >= kappa: a mean of its samples, with weights of one sign, or
    // nearly) keeps pbrt's division even where its weight sum is small
    // against its neighbours' (strong upsampling, where the output pixels'
    // weight sums alternate with the input's grid).
    const bool grid = m_stable && m_grid_w > 0;
    std::vector<double> cx, cy;
    if (grid) {
        const int N = m_p.table;
        auto axis = [&](int start, int count, int nsrc, double step, double width, bool xaxis) {
            // (No input pixel within the radius: nothing to divide, c = 0.)
            std::vector<double> c(size_t(count), 0.0);
            for (int k = 0; k < count; ++k) {
                const int X = start + k;
                const int i0 = std::max(0, int(std::floor((X - width + 0.5) / step - 0.5)) - 1);
                const int i1 = std::min(nsrc - 1, int(std::ceil((X + width + 0.5) / step - 0.5)) + 1);
                double sum = 0, sabs = 0;
                for (int i = i0; i <= i1; ++i) {
                    const double d = X - (float((i + 0.5) * step) - 0.5f);
                    if (std::abs(d) > width)
                        continue;
                    double w1;
                    if (N > 0) {
                        const int ix = std::min(int(std::abs(d) * (N / width)), N - 1);
                        const double u = (ix + 0.5) * width / N;
                        w1 = xaxis ? m_f->fx(u) : m_f->fy(u);
                    } else {
                        w1 = xaxis ? m_f->fx(d) : m_f->fy(d);
                    }
                    sum += w1, sabs += std::abs(w1);
                }
                if (sabs > 0)
                    c[size_t(k)] = std::abs(sum) / sabs;
            }
            return c;
        };
        cx = axis(m_x0, nx, m_grid_w, m_grid_sx, m_xw, true);
        cy = axis(m_y0, ny, m_grid_h, m_grid_sy, m_yw, false);
    }
    // Every pixel's k * W (the test), made separably for a whole row: 1 2 1
    // along x in each of the three rows (h = 2 W_x + W_x-1 + W_x+1, in that
    // order, the terms outside the film left out), then 1 2 1 down them
    // (2 h_y + h_y-1 + h_y+1); k * 1 likewise (in convert: hv, and along
    // x).  The sums of a treated pixel (rare where samples are dense) are
    // made directly.  A film row's h is made once for the three rows that
    // read it (HRows: a thread converts a run of rows in order), from its
    // weights copied out of the accumulation first, so that both loops run
    // over contiguous doubles; every value is the one the per-pixel sums
    // gave, bit for bit.
    struct HRows {
        int tag[3] = {INT_MIN, INT_MIN, INT_MIN};  // the film row each slot holds
        std::vector<double> h[3], w, kw;
    };
    auto hrow = [&](HRows& c, int r) -> const double* {
        const int slot = ((r % 3) + 3) % 3;
        std::vector<double>& h = c.h[slot];
        if (c.tag[slot] == r)
            return h.data();
        c.tag[slot] = r;
        h.assign(size_t(nx), 0.0);  // a row outside the film: no weight
        if (r < 0 || r >= ny)
            return h.data();
        c.w.resize(size_t(nx));
        const float* src = acc_row(r) + nch;
        double* w = c.w.data();
        for (int x = 0; x < nx; ++x)
            w[x] = src[size_t(x) * ps];
        h[0] = 2.0 * w[0];
        if (nx > 1)
            h[0] += w[1];
        for (int x = 1; x + 1 < nx; ++x)
            h[size_t(x)] = 2.0 * w[x] + w[x - 1] + w[x + 1];
        if (nx > 1)
            h[size_t(nx - 1)] = 2.0 * w[nx - 1] + w[nx - 2];
        return h.data();
    };
    // k * W along film row y, into c.kw.  (A row outside the film adds +0,
    // which changes nothing the test reads: at most the sign of a zero k *
    // W, whose magnitude decides.)
    auto kline = [&](HRows& c, int y) {
        const double* u = hrow(c, y - 1);
        const double* m = hrow(c, y);
        const double* d = hrow(c, y + 1);
        c.kw.resize(size_t(nx));
        double* kw = c.kw.data();
        for (int x = 0; x < nx; ++x)
            kw[x] = 2.0 * m[x] + u[x] + d[x];
    };
    // The binomial kernel of radius R (kBinomial: a product of two along x
    // and y) around pixel x of row y, over the pixels inside the film: sum
    // k W into w, sum k into ks.
    // (R, and below the channel count, are given as std::integral_constant
    // where the caller knows them, so that the loops over the neighbours of
    // an interior pixel and over the channels unroll.)
    auto inside = [&](const float* const* rows, int R, int x) {
        return x >= R && x + R < nx && rows[2 - R] && rows[2 + R];
    };
    auto neighbourhood = [&](const float* const* rows, auto Rc, int x, double& w, double& ks) {
        constexpr int R = decltype(Rc)::value;
        const double* k = kBinomial[R - 1];
        w = 0, ks = 0;
        auto add = [&](const float* row, int i, int j) {
            w += k[j + 2] * k[i - x + 2] * row[size_t(i) * ps + nch];
            ks += k[j + 2] * k[i - x + 2];
        };
        if (inside(rows, R, x)) {
            // Separably, each row's sum along x first: five short sums
            // side by side rather than one chain of (2R + 1)^2 additions.
            double hr[2 * R + 1];
#pragma GCC unroll 5
            for (int j = -R; j <= R; ++j) {
                const float* row = rows[j + 2] + size_t(x - R) * ps + nch;
                double h = 0;
#pragma GCC unroll 5
                for (int i = 0; i <= 2 * R; ++i)
                    h += k[i + 2 - R] * row[size_t(i) * ps];
                hr[j + R] = h;
            }
#pragma GCC unroll 5
            for (int j = -R; j <= R; ++j)
                w += k[j + 2] * hr[j + R];
            ks = R == 1 ? 16.0 : 256.0;  // (sum k)^2
            return;
        }
        for (int j = -R; j <= R; ++j) {
            const float* row = rows[j + 2];
            if (!row)
                continue;
            for (int i = std::max(0, x - R); i <= std::min(nx - 1, x + R); ++i)
                add(row, i, j);
        }
    };
    // The robust neighbourhood estimate of level R (1: 3 x 3, 2: 5 x 5)
    // around pixel x: the film with the filter k * f as above, each
    // neighbour's sums weighted by how well its value agrees with the
    // neighbourhood's median -- a one-step robust M-estimate about the
    // median (Huber, "Robust Statistics", 1981, ch. 6; in images the
    // median-guided weights of a robust bilateral filter).  With eps =
    // kappa (k * |W|) / (k * 1):
    //   y_q = sum over colour channels of S_q W_q / max(W_q^2, eps^2) (the
    //     neighbour's value S_q / W_q, pulled to 0 as its own weights
    //     cancel: bounded and continuous), m = the median of the y_q;
    //   rho_q = 1 for |y_q - m| <= s / 8, 0 for |y_q - m| >= s / 4, smooth
    //     between, with s = |m| + the median of |y_q - m| + tau, tau =
    //     10^-3 of the film's mean value (sum |colour S| / sum |W| over the
    //     film: without a floor the band shrinks to nothing where most
    //     neighbours are exactly black, and a lit sample entering one's
    //     footprint would drop it at once): a neighbour
    //     across an edge, or one whose footprint holds a light the pixel's
    //     does not, is left out (the band chosen by measurement: at s / 2
    //     .. s a 10^4 sun's faint tail, +20 .. +90 % in the neighbours
    //     around its reach, still came in; docs/samples.md);
    //   out = (sum k rho S) / (sum k rho W): every channel, alpha too, takes
    //     the same weights (one linear estimator); with rho = 1 everywhere
    //     it is the film with the filter k * f exactly.
    // Returns A = (sum k rho W) / (sum k W), the part of the neighbourhood's
    // weight kept; out is set only where A > 0.  Where A < kappa (the
    // caller then blends towards them), `plain` is set to the plain
    // estimate (k * S) / (k * W), from the same neighbours.
    // The key's channels: the colour ones (neither alpha nor data), or every
    // channel where there are none.
    unsigned key = 0;  // bit c: channel c is in the key (nch <= 16, init)
    for (int c = 0; c < nch; ++c)
        if (c != m_alpha && !m_data[size_t(c)])
            key |= 1u << c;
    if (!key)
        key = (1u << nch) - 1;
    // tau, the band's floor: over the whole film, once (its rows in
    // parallel; only where some pixel may be treated).
    // Calls f with the channel count as a constant where it is 3 or 4, so
    // that the loops over the channels unroll, else with 0 (the count read
    // at run time).
    auto with_nch = [nch](auto&& f) {
        if (nch == 3)
            f(std::integral_constant<int, 3>());
        else if (nch == 4)
            f(std::integral_constant<int, 4>());
        else
            f(std::integral_constant<int, 0>());
    };
    double tau = 0;
    if (m_stable) {
        std::vector<double> vs(size_t(ny), 0.0), ws(size_t(ny), 0.0);
        auto row = [&](auto NCc, int y) {
            const int nc = decltype(NCc)::value ? decltype(NCc)::value : nch;
            const float* px = acc_row(y);
            double v = 0, w = 0;
            for (int x = 0; x < nx; ++x, px += ps) {
                double sum = 0;
                for (int c = 0; c < nc; ++c)
                    if (key >> c & 1)
                        sum += px[c];
                v += std::abs(sum), w += std::abs(px[nc]);
            }
            vs[size_t(y)] = v, ws[size_t(y)] = w;
        };
        parallel_for(int64_t(0), int64_t(ny), [&](int64_t y) {
            with_nch([&](auto NCc) { row(NCc, int(y)); });
        }, coarse(nthreads));
        double v = 0, w = 0;
        for (int y = 0; y < ny; ++y)
            v += vs[size_t(y)], w += ws[size_t(y)];
        tau = w > 0 ? 1e-3 * v / w : 0.0;
    }
    // Whether the key is channels 0, 1, 2 (RGB, RGBA): their sum is then
    // made without testing the key's bits.
    const bool rgb_key = key == 7u;
    auto robust = [&](auto NCc, const float* const* rows, auto Rc, int x, double* out, double* plain) {
        constexpr int R = decltype(Rc)::value;
        const int nc = decltype(NCc)::value ? decltype(NCc)::value : nch;
        const double* k = kBinomial[R - 1];
        // The neighbours, each array in their order (rows, then x): the
        // loops below over them read contiguous values.
        const float* pq[25];    // each neighbour's sums
        double kq[25], wq[25];  // its kernel weight; its weight sum
        int n = 0;
        double ks = 0, kaw = 0, kw = 0;
        auto add = [&](const float* row, int i, int j) {
            const float* p = row + size_t(i) * ps;
            const double kk = k[j + 2] * k[i - x + 2], w = p[nc];
            pq[n] = p, kq[n] = kk, wq[n] = w, ++n;
            ks += kk, kaw += kk * std::abs(w), kw += kk * w;
        };
        if (inside(rows, R, x)) {
#pragma GCC unroll 5
            for (int j = -R; j <= R; ++j)
#pragma GCC unroll 5
                for (int i = x - R; i <= x + R; ++i)
                    add(rows[j + 2], i, j);
        } else {
            for (int j = -R; j <= R; ++j) {
                const float* row = rows[j + 2];
                if (!row)
                    continue;
                for (int i = std::max(0, x - R); i <= std::min(nx - 1, x + R); ++i)
                    add(row, i, j);
            }
        }
        // (k * S) / (k * W), in the neighbours' order.
        auto set_plain = [&] {
            for (int c = 0; c < nc; ++c) {
                double a = 0;
                for (int q = 0; q < n; ++q)
                    a += kq[q] * pq[q][c];
                plain[c] = a / kw;
            }
        };
        const double eps = kappa * kaw / ks;
        if (!(eps > 0) || kw == 0) {
            if (kw != 0)
                set_plain();
            return 0.0;
        }
        double ys[25], sorted[32];  // (sorted: room for the network's padding, which median() fills)
        const double eps2 = eps * eps;
        for (int q = 0; q < n; ++q) {
            const float* p = pq[q];
            double y = 0;
            if (nc >= 3 && rgb_key) {
                y += p[0];
                y += p[1];
                y += p[2];
            } else {
                for (int c = 0; c < nc; ++c)
                    if (key >> c & 1)
                        y += p[c];
            }
            const double w = wq[q];
            sorted[q] = ys[q] = y * w / max_of(w * w, eps2);
        }
        // The median (the mean of the middle two for an even count): of 9 by
        // Paeth's network; of fewer (at the film's edges) or 25 (the 5 x 5
        // level) by Batcher's, the values padded with +inf to 16 or 32;
        // both without branches.  std::nth_element's introselect cost more
        // than the rest of the estimate.
        auto median = [n](double* v) {
            if (n == 9)  // the interior: Paeth's 19-exchange network
                return median9(v);
            std::fill(v + n, v + (n <= 16 ? 16 : 32), std::numeric_limits<double>::infinity());
            if (n <= 16)
                batcher_sort<16>(v);
            else
                batcher_sort<32>(v);
            return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
        };
        const double m = median(sorted);
        // The scale: |m| and the median absolute deviation about it (so that
        // rho's band does not shrink to nothing where m passes 0).
        double dq[25];
        for (int q = 0; q < n; ++q)
            sorted[q] = dq[q] = std::abs(ys[q] - m);
        const double am = std::abs(m) + median(sorted) + tau;
        // Each neighbour's weight k rho: rho = 1 within s / 8 of the median,
        // 0 beyond s / 4, smooth between ((s / 4 - d) / (s / 8)).
        double om[25];
        if (am > 0) {
            const double inv = 8 / am;
            for (int q = 0; q < n; ++q) {
                const double u = clamp01(2 - dq[q] * inv);
                om[q] = kq[q] * (u * u * (3 - 2 * u));
            }
        } else {
            for (int q = 0; q < n; ++q)
                om[q] = kq[q] * (dq[q] == 0 ? 1.0 : 0.0);
        }
        double sw = 0, a[16];  // nch <= 16 (init)
        std::fill(a, a + nc, 0.0);
        for (int q = 0; q < n; ++q) {
            // A neighbour outside the band adds nothing (not even 0 * Inf
            // from a sum past float's range): selected, not branched on,
            // since which neighbours those are follows the data.
            const double o = om[q];
            const bool in = o != 0;
            const float* p = pq[q];
            sw += in ? o * wq[q] : 0.0;
            for (int c = 0; c < nc; ++c)
                a[c] += in ? o * p[c] : 0.0;
        }
        const double A = sw / kw;
        if (!(A >= kappa))
            set_plain();
        if (!(A > 0))
            return 0.0;  // (NaN too: sums past float's range)
        for (int c = 0; c < nc; ++c)
            out[c] = a[c] / sw;
        return A;
    };
    // How far Q moves from the 3 x 3 estimate to the 5 x 5 one for the
    // sums alone: all the way without 3 x 3 weight, not at all without 5 x 5.
    auto t1_raw = [&](bool ok1, bool ok2, double Wn1, double Wn2) {
        return !ok1 ? 1.0 : ok2 ? smooth(Wn1 / Wn2) : 0.0;
    };
    // Each row's counts of pixels with no weight and treated.
    std::vector<int64_t> zero(size_t(ny), 0), treated(size_t(ny), 0);
    // The rest of the test, and the treatment, for a pixel that is not
    // clearly well-conditioned (rare where the samples are dense: out of
    // line, so that the row loop's common path stays short): its t, and
    // its neighbourhood's estimate Q in q (q2, q3: scratch of nch).
    using One = std::integral_constant<int, 1>;
    using Two = std::integral_constant<int, 2>;
    auto treat = [&](auto NCc, const float* const* rows, int x, int y, double W, double kw1, double ks1,
                     double* q, double* q2, double* q3) __attribute__((noinline)) {
        const int nc = decltype(NCc)::value ? decltype(NCc)::value : nch;
        double t = 0;
        const double Wn1 = kw1 / ks1;
        const bool ok1 = std::abs(Wn1) >= min_weight;
        // Without a neighbourhood weight to compare with, a pixel
        // with weight of its own is left to pbrt's rule; one without
        // is treated.
        const double r0 = ok1 ? W / Wn1 : std::abs(W) >= min_weight ? 1.0 : 0.0;
        // (Image mode: t is also 0 where the pixel's own weights
        // do not cancel, and blends in as c falls below kappa.)
        const double tc = grid ? smooth(cx[size_t(x)] * cy[size_t(y)]) : 1.0;
        if (r0 < kappa && tc > 0) {
            double kw2, ks2;
            neighbourhood(rows, Two(), x, kw2, ks2);
            const double Wn2 = kw2 / ks2;
            const bool ok2 = std::abs(Wn2) >= min_weight;
            if (ok1 || ok2) {  // else no weight anywhere near: pbrt's rule
                ++treated[size_t(y)];
                t = smooth(r0) * tc;
                // Q: the 3 x 3 robust estimate, moved towards the 5 x 5
                // one by t1 where the 3 x 3 sums collapse against the
                // 5 x 5 ones (Wn1 / Wn2 below kappa) or the agreeing
                // neighbours keep too little of their weight (A1 below
                // kappa); the 5 x 5 robust estimate likewise towards
                // the plain (k * k * S) / (k * k * W) (A2): a light
                // in a neighbour's footprint is carried in only where
                // no agreeing estimate is left.
                const double t1r = t1_raw(ok1, ok2, Wn1, Wn2);
                const double A1 = t1r < 1 ? robust(NCc, rows, One(), x, q, q3) : 0.0;
                const double t1 = 1 - (1 - t1r) * (1 - smooth(A1));
                if (t1 > 0) {
                    // Without 5 x 5 weight (ok1 alone), the plain 3 x 3
                    // sums (robust() left them in q3: A1 < kappa here).
                    const double s2 = ok2 ? smooth(robust(NCc, rows, Two(), x, q2, q3)) : 1.0;
                    if (s2 > 0)
                        for (int c = 0; c < nc; ++c)
                            q2[c] = (s2 < 1 ? (1 - s2) * q2[c] : 0.0) + s2 * q3[c];
                    for (int c = 0; c < nc; ++c)
                        q[c] = (t1 < 1 ? (1 - t1) * q[c] : 0.0) + t1 * q2[c];
                }
            }
        }
        return t;
    };
    // Each channel's clamp, fixed for the film (looked up in the row loop
    // rather than tested from the film's members and options per pixel):
    // alpha to [0, 1]; a colour channel at 0 (pbrt clamps negative pixels)
    // unless --keep-negative; a data channel as it is.
    enum : unsigned char { kClampAlpha, kClampFloor, kClampNone };
    unsigned char clamp_kind[16];  // nch <= 16 (init)
    for (int c = 0; c < nch; ++c)
        clamp_kind[c] = c == m_alpha ? kClampAlpha
                        : !m_p.keep_negative && !m_data[size_t(c)] ? kClampFloor
                                                                    : kClampNone;
    // pbrt's premultiplyalpha: the colour channels (neither alpha nor data) times alpha.
    const bool premultiply = m_alpha >= 0 && !m_p.straight_alpha && !m_premultiplied;
    bool colour[16];
    for (int c = 0; c < nch; ++c)
        colour[c] = c != m_alpha && !m_data[size_t(c)];
    // ks1 / hv, the 1 2 1 kernel's sum along x, for a row's first pixel,
    // the others, and its last (a film one pixel wide: its first alone).
    const double ksx[3] = {nx > 1 ? 3.0 : 2.0, 4.0, 3.0};
    // (all_floor: every channel is a colour one clamped at 0, RGB's case,
    // given to convert as a constant so that its clamp is not looked up.)
    bool all_floor = true;
    for (int c = 0; c < nch; ++c)
        all_floor = all_floor && clamp_kind[c] == kClampFloor;
    // Row y, on its own (rows are converted in parallel): its counts in
    // zero[y], treated[y].
    auto convert = [&](auto NCc, auto FloorC, int y, HRows& hr, double* q, double* q2, double* q3) {
        // (The channel count, a constant where the caller knows it.)
        const int nch = decltype(NCc)::value ? decltype(NCc)::value : this->m_nch;
        float* out = static_cast<float*>(img.pixeladdr(m_x0, m_y0 + y));
        const float* px = acc_row(y);
        // The rows y - 2 .. y + 2 inside the film (rows outside have no weight).
        const float* rows[5];
        for (int j = -2; j <= 2; ++j)
            rows[j + 2] = m_stable && y + j >= 0 && y + j < ny ? acc_row(y + j) : nullptr;
        const double hv = 2.0 + (y > 0) + (y + 1 < ny);
        // ks1 for each place in the row, and the fast test's threshold
        // min_weight * ks1 * (1 + 1e-9), made once per row as the test made them.
        double ks_of[3], thr_of[3];
        for (int i = 0; i < 3; ++i)
            ks_of[i] = ksx[i] * hv, thr_of[i] = min_weight * ks_of[i] * (1 + 1e-9);
        if (m_stable)
            kline(hr, y);
        const double* kws = hr.kw.data();
        for (int x = 0; x < nx; ++x, px += ps, out += nch) {
            const double W = px[nch];
            double t = 0;
            if (m_stable) {
                // The neighbourhood fallback (film.h), from pbrt's sums alone.
                // k = [1 2 1]^T [1 2 1] over the pixel and its 8 neighbours
                // (renormalised over those inside the film): k * W and k * S
                // are the film's sums for the filter k * f, which reaches one
                // pixel farther and holds the samples of nine footprints, so
                // that its negative lobes cancel far less often.  r = W / Wn,
                // Wn = (k * W) / (k * 1) the neighbourhood's mean weight sum,
                // is about 1 where the samples are uniform; below kappa the
                // pixel's own sums have collapsed (its samples fell on the
                // lobes, or none reached it), and it blends pbrt's S / W into
                // Q, the neighbourhood's robust estimate (`robust` above: k *
                // S over k * W with each neighbour weighted by how near its
                // value lies to the neighbourhood's median, so that a light
                // in a neighbour's footprint, or the far side of an edge, is
                // not carried into a pixel whose own footprint has none), by
                // t rising smoothly from 0 at r = kappa to 1 at r = kappa /
                // 2: |S / W| stays bounded by the neighbourhood's where it is
                // still used.  Q is treated the same way in turn, against the
                // 5 x 5 binomial kernel k * k: where the neighbourhood's own
                // Wn collapses against the wider one's, Q blends into the 5 x
                // 5 estimate.  Every channel, alpha too, takes the same
                // weights: one linear estimator per pixel.
                const int xc = x == 0 ? 0 : x + 1 < nx ? 1 : 2;
                const double kw1 = kws[x], ks1 = ks_of[xc];
                // Most pixels are clearly well-conditioned: r = W / Wn1 >=
                // kappa with room to spare, tested without dividing (ks1 > 0;
                // a division by a negative Wn1 turns the inequality round),
                // with a margin far above the rounding of either side, so
                // that every pixel this skips is one the test below keeps
                // (r0 >= kappa, t = 0): the image is the same bit for bit,
                // and the two divisions, in one chain, leave the common path.
                const double akw1 = std::abs(kw1);
                if (!(akw1 >= thr_of[xc] &&
                      (kw1 > 0 ? W : -W) * ks1 >= kappa * akw1 * (1 + 1e-9)))
                    t = treat(NCc, rows, x, y, W, kw1, ks1, q, q2, q3);
            }
            // pbrt's division (where r >= kappa, exactly as --normalize pbrt):
            // negative lobes (mitchell, sinc) can cancel: no reliable value.
            if (t == 0 && !(std::abs(W) >= min_weight)) {
                ++zero[size_t(y)];
                for (int c = 0; c < nch; ++c)
                    out[c] = 0;
                continue;
            }
            auto put = [&](int c, double v) {
                if (decltype(FloorC)::value)
                    v = max_of(0.0, v);
                else if (clamp_kind[c] == kClampAlpha)
                    v = clamp01(v);
                else if (clamp_kind[c] == kClampFloor)
                    v = max_of(0.0, v);  // pbrt clamps negative pixels
                // (A sum past float's range, Inf, is the largest float, not
                // black; a NaN, Inf - Inf from lobes of both signs, is 0.)
                out[c] = std::isnan(v) ? 0.0f : float(clamp_of(v, -3.0e38, 3.0e38));
            };
            if (t == 0)
                for (int c = 0; c < nch; ++c)
                    put(c, px[c] / W);
            else
                for (int c = 0; c < nch; ++c)
                    put(c, t * q[c] + (t < 1 ? (1 - t) * (px[c] / W) : 0.0));
            if (premultiply)
                for (int c = 0; c < nch; ++c)
                    if (colour[c])
                        out[c] *= out[m_alpha];
        }
    };
    // Block by block, each block's rows in parallel (the result is the same
    // for any thread count: each pixel is computed alone).  After a block,
    // those that no later row reads (rows more than `reach` above the next
    // block) are given back: a block of 64 rows of a large film is its own
    // mapping, or its pages dropped, so the film and its image are never
    // both whole.
    int given = 0;  // blocks given back so far
    for (int y0 = 0; y0 < ny; y0 += kBlockRows) {
        const int y1 = std::min(ny, y0 + kBlockRows);
        // (Each thread a run of rows, in order, for HRows.)
        parallel_chunks(y0, y1, nthreads, [&](int64_t b0, int64_t b1) {
            HRows hr;
            std::vector<double> q(size_t(nch) * 3, 0.0);
            auto run = [&](auto NCc, auto FloorC) {
                for (int64_t y = b0; y < b1; ++y)
                    convert(NCc, FloorC, int(y), hr, q.data(), q.data() + nch, q.data() + 2 * nch);
            };
            if (nch == 3 && all_floor)
                run(std::integral_constant<int, 3>(), std::true_type());
            else
                with_nch([&](auto NCc) { run(NCc, std::false_type()); });
        });
        for (; take && y1 < ny && (given + 1) * kBlockRows - 1 + reach < y1; ++given) {
            std::vector<float>& block = (*give_back)[size_t(given)];
            drop_pages(block.data(), block.size() * sizeof(float));
            std::vector<float>().swap(block);
        }
    }
    if (take) {
        for (auto& block : *give_back)
            drop_pages(block.data(), block.size() * sizeof(float));
        give_back->clear();
    }
    int64_t nzero = 0, ntreated = 0;
    for (int y = 0; y < ny; ++y)
        nzero += zero[size_t(y)], ntreated += treated[size_t(y)];
    if (zero_weight)
        *zero_weight = nzero;
    if (stabilized)
        *stabilized = ntreated;
    return img;
}

bool parse_crop(const std::string& text, double crop[4], std::string& err)
{
    auto v = Strutil::extract_from_list_string<float>(text, 4, -1.0f);
    if (v.size() != 4 || std::count(text.begin(), text.end(), ',') != 3) {
        err = "'" + text + "' is not X0,X1,Y0,Y1";
        return false;
    }
    if (!(v[0] >= 0 && v[0] < v[1] && v[1] <= 1 && v[2] >= 0 && v[2] < v[3] && v[3] <= 1)) {
        err = "need 0 <= X0 < X1 <= 1 and 0 <= Y0 < Y1 <= 1";
        return false;
    }
    for (int i = 0; i < 4; ++i)
        crop[i] = v[i];
    return true;
}

void Film::set_data_channels(const std::vector<int>& data)
{
    m_data.assign(size_t(m_nch), 0);
    for (int c : data)
        if (c >= 0 && c < m_nch)
            m_data[size_t(c)] = 1;
}

// ---- FrameFilm

bool FrameFilm::start(int xres, int yres, const std::vector<std::string>& channels, int alpha,
                      const std::string& colorspace, int64_t max_pixels, std::string& err,
                      double stretch_x, double stretch_y)
{
    m_p.xres = xres, m_p.yres = yres;
    m_channels = channels;
    m_colorspace = colorspace;
    if (double(xres) * yres > double(max_pixels)) {
        err = Strutil::fmt::format("resolution {}x{} is more than --max-pixels {}", xres, yres,
                                   max_pixels);
        return false;
    }
    // --max-memory (memory.h): the accumulation (each channel and the
    // weight, in float, whatever the normalisation), the image made from
    // it, a batch of records.
    const double px = double(xres) * yres, nch = double(channels.size());
    if (!memory_allows(px * Film::bytes_per_pixel(int(channels.size())) + px * 4 * nch
                           + 64.0 * (1 << 20),
                       Strutil::fmt::format("a {}x{} film of {} channels", xres, yres, channels.size()),
                       err))
        return false;
    m_scaled.reset();
    if (stretch_x > 1 || stretch_y > 1)
        m_scaled = std::make_unique<ScaledFilter>(*m_f, std::max(1.0, stretch_x), std::max(1.0, stretch_y));
    if (!m_film.init(m_p, filter(), int(channels.size()), alpha, err))
        return false;
    // Data channels by the tools' rule (channels.h); a frame without colour
    // channels (a stream of Z alone) is filmed as before, every channel alike.
    ImageSpec names(1, 1, int(channels.size()), TypeFloat);
    names.channelnames = channels;
    ChannelRoles roles;
    std::string why;
    m_film.set_data_channels(channel_roles(names, m_layer, roles, why) ? roles.data : std::vector<int>{});
    return true;
}

bool FrameFilm::image(ImageBuf& out, const ColorConfig& cfg, const std::string& to,
                      const ImageSpec* source, int nthreads, std::string& err,
                      int64_t* zero_weight, int64_t* stabilized) const
{
    out = m_film.image(m_channels, zero_weight, stabilized, nthreads);
    return finish(out, cfg, to, source, nthreads, err);
}

bool FrameFilm::take_image(ImageBuf& out, const ColorConfig& cfg, const std::string& to,
                           const ImageSpec* source, int nthreads, std::string& err,
                           int64_t* zero_weight, int64_t* stabilized)
{
    out = m_film.take_image(m_channels, zero_weight, stabilized, nthreads);
    return finish(out, cfg, to, source, nthreads, err);
}

bool FrameFilm::finish(ImageBuf& out, const ColorConfig& cfg, const std::string& to,
                       const ImageSpec* source, int nthreads, std::string& err) const
{
    out.specmod().attribute("oiio:ColorSpace", m_colorspace);
    if (!to.empty()) {
        if (out.nchannels() < 3) {
            err = "--to needs 3 colour channels";
            return false;
        }
        auto proc = cfg.processor(m_colorspace, to, err);
        if (!proc)
            return false;
        apply_processor(out, proc, nthreads);
        out.specmod().attribute("oiio:ColorSpace", cfg.find(to));
    }
    if (source) {  // the input's metadata travels, as through the other tools
        ParamValueList meta = source->extra_attribs;
        for (const auto& a : out.spec().extra_attribs)
            meta.add_or_replace(a);
        out.specmod().extra_attribs = meta;
    }
    return true;
}

std::string FrameFilm::warning() const
{
    // Samples outside a crop window are normal; all of them outside is not.
    const Film& f = m_film;
    if (f.nonfinite() || (f.samples() > 0 && f.outside() == f.samples()))
        return Strutil::fmt::format("{} samples outside the film and {} with NaN/Inf skipped",
                                    f.outside(), f.nonfinite());
    return "";
}

std::string FrameFilm::summary(int64_t zero_weight, int64_t stabilized) const
{
    std::string norm = m_p.normalize == Normalize::Pbrt ? "normalize pbrt"
                       : m_film.stable()
                           ? Strutil::fmt::format("normalize stable: {} ill-conditioned pixels blended "
                                                  "towards their neighbourhood (kappa {:g})",
                                                  stabilized, m_p.kappa)
                           : "normalize stable: no negative lobes";
    return Strutil::fmt::format("{} samples ({} outside the film, {} NaN/Inf, skipped), {} filter "
                                "{:g}x{:g}, table {}, {} pixels with no weight (set to 0), {}",
                                m_film.samples(), m_film.outside(), m_film.nonfinite(),
                                filter().name(), filter().xwidth(), filter().ywidth(), m_p.table,
                                zero_weight, norm);
}

}  // namespace hdrfilm
