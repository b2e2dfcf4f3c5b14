#include "hdrfilm/parallel.h"
#include "hdrfilm/dither.h"

#include "hdrfilm/algo.h"
#include "hdrfilm/channels.h"

#include <OpenImageIO/imagebufalgo_util.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace hdrfilm {

using namespace OIIO;

uint64_t seed_from_string(const std::string& s)
{
    uint64_t h = 14695981039346656037ull;  // FNV-1a, 64-bit: its offset basis and prime
    for (unsigned char c : s)
        h = (h ^ c) * 1099511628211ull;
    return h;
}

namespace {

// SplitMix64 finaliser: a counter-based generator, so every pixel's noise
// depends only on (seed, x, y, channel) -- the same bytes for any thread count.
inline uint64_t mix(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

// The noise seed of one pixel's channel: a function of (seed, x, y, c) only.
inline uint64_t pixel_hash(uint64_t seed, int x, int y, int c)
{
    return mix(seed ^ mix((uint64_t(uint32_t(y)) << 32 | uint32_t(x)) * 16 + uint64_t(c)));
}

// Uniform in [0,1), 24 bits.
inline float unit(uint64_t h) { return float(h >> 40) * (1.0f / 16777216.0f); }

// Bayer's 8x8 ordered-dither index matrix, made by the recursive rule
// M(2n) = [4M, 4M+2; 4M+3, 4M+1].
struct Bayer8 {
    int m[8][8];
    Bayer8()
    {
        m[0][0] = 0;
        for (int n = 1; n < 8; n *= 2)
            for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x) {
                    int v = 4 * m[y][x];
                    m[y][x] = v;
                    m[y][x + n] = v + 2;
                    m[y + n][x] = v + 3;
                    m[y + n][x + n] = v + 1;
                }
    }
};

}  // namespace

const std::vector<uint16_t>& blue_noise_mask()
{
    // Made at build time by make_blue_noise_mask() (gen_blue_noise.cpp), so
    // no run pays the ~40 ms it takes.
    static const std::vector<uint16_t> mask = {
#include "blue_noise_table.inc"
    };
    return mask;
}

namespace {

inline float quantize(float v, float maxv)
{
    // Round to nearest (floor(v + 0.5)), clamp to [0, max]; NaN (not
    // produced from finite input) becomes 0.  Below 0 the answer is 0
    // whatever the floor; at or above it the floor is the truncation, done
    // by int conversion (std::floor is a libm call without SSE4.1), exact
    // below 2^31 and past 2^24 a no-op on floats that are integers already.
    const float t = v + 0.5f;
    if (!(t >= 0.0f))
        return 0.0f;
    const float q = t < 2147483648.0f ? float(int32_t(t)) : std::floor(t);
    return std::min(q, maxv);
}

void floyd_steinberg(ImageBuf& dst, const ImageBuf& src, ROI roi, float maxv, int nq,
                     int nthreads)
{
    const int w = roi.width(), h = roi.height();
    // Channels are independent: one thread per channel.
    parallel_rows(0, nq, nthreads, [&](int64_t c) {
        std::vector<float> cur(w + 2, 0.0f), next(w + 2, 0.0f);  // error, 1-padded
        for (int j = 0; j < h; ++j) {
            const int y = roi.ybegin + j;
            const bool ltr = (j % 2) == 0;  // serpentine scan
            const bool last_row = j == h - 1;
            for (int k = 0; k < w; ++k) {
                const int i = ltr ? k : w - 1 - k;
                const int x = roi.xbegin + i;
                const float in = static_cast<const float*>(src.pixeladdr(x, y))[c] * maxv;
                const float want = in + cur[i + 1];
                const float q = quantize(want, maxv);
                static_cast<float*>(dst.pixeladdr(x, y))[c] = q / maxv;
                const float e = want - q;
                // Weights 7/16 ahead, 3/16 behind-below, 5/16 below,
                // 1/16 ahead-below; those falling off the image are dropped
                // and the rest renormalised, so the total is conserved.
                const int d = ltr ? 1 : -1;
                const bool ahead = ltr ? i + 1 < w : i - 1 >= 0;
                const bool behind = ltr ? i - 1 >= 0 : i + 1 < w;
                float wa = ahead ? 7.f : 0.f;
                float wbb = (!last_row && behind) ? 3.f : 0.f;
                float wb = !last_row ? 5.f : 0.f;
                float wab = (!last_row && ahead) ? 1.f : 0.f;
                const float total = wa + wbb + wb + wab;
                if (total > 0) {
                    const float s = e / total;
                    cur[i + 1 + d] += wa * s;
                    next[i + 1 - d] += wbb * s;
                    next[i + 1] += wb * s;
                    next[i + 1 + d] += wab * s;
                }
            }
            std::swap(cur, next);
            std::fill(next.begin(), next.end(), 0.0f);
        }
    });
}

}  // namespace

bool dither(ImageBuf& dst, const ImageBuf& src, const DitherParams& p, ROI roi, int nthreads)
{
    const bool in_place = &dst == &src;
    // Colour and alpha are quantized; data channels (channels.h) are kept.
    const int nq = src.initialized() ? display_channels(src.spec()) : 0;
    if (!prep(dst, src, roi, 1, "dither", nq == src.nchannels() ? kPrepWritesAll : kPrepDefault))
        return false;
    const float maxv = float(p.max_value);
    if (p.method == DitherMethod::FloydSteinberg) {
        if (in_place) {  // error diffusion reads ahead of where it writes
            ImageBuf copy = src.copy(TypeFloat);
            floyd_steinberg(dst, copy, roi, maxv, nq, nthreads);
        } else {
            floyd_steinberg(dst, src, roi, maxv, nq, nthreads);
        }
        return true;
    }
    static const Bayer8 bayer;
    const std::vector<uint16_t>* mask
        = p.method == DitherMethod::BlueNoise ? &blue_noise_mask() : nullptr;
    const float a2 = 2.0f * p.amplitude;
    const int nch = src.nchannels();
    // Per channel, a different toroidal offset of the mask (decorrelates the
    // channels' noise), derived from the seed.
    int ox[16], oy[16];
    for (int c = 0; c < 16; ++c) {
        uint64_t h = mix(p.seed * 16 + uint64_t(c));
        ox[c] = int(h % kBlueNoiseSize);
        oy[c] = int((h >> 32) % kBlueNoiseSize);
    }
    // One loop per method (the method chosen once, not per value): the
    // noise function is inlined into each.
    auto run = [&](auto noise) {
        ImageBufAlgo::parallel_image(roi, paropt(nthreads), [&](ROI r) {
            // Where every channel is quantized (no data channels), a row's
            // noise is made first, then its values are quantized in one
            // loop over the row that the compiler vectorizes: the same
            // operations on the same values as the loop below, so the same
            // bits.  (v + noise is at most 2 max + 16 < 2^31, so quantize's
            // truncation is the int conversion alone, and a negative t,
            // where quantize gives 0, truncates to at most 0, which the max
            // with 0 makes +0.)
            const int n = r.width() * nch;
            std::vector<float> row_noise(nq == nch ? size_t(n) : 0);
            for (int y = r.ybegin; y < r.yend; ++y) {
                const float* in = static_cast<const float*>(src.pixeladdr(r.xbegin, y));
                float* out = static_cast<float*>(dst.pixeladdr(r.xbegin, y));
                if (nq == nch) {
                    float* nz = row_noise.data();
                    for (int x = r.xbegin; x < r.xend; ++x)
                        for (int c = 0; c < nch; ++c)
                            *nz++ = noise(x, y, c);
                    nz = row_noise.data();
                    for (int i = 0; i < n; ++i) {
                        float v = in[i];
                        v = v - v == 0.0f ? v : (v > 0 ? 1.0f : 0.0f);  // std::isfinite(v)
                        v = std::clamp(v, -1.0f, 2.0f) * maxv;
                        const float t = v + nz[i] + 0.5f;
                        const float q = std::min(std::max(float(int32_t(t)), 0.0f), maxv);
                        out[i] = q / maxv;
                    }
                    continue;
                }
                for (int x = r.xbegin; x < r.xend; ++x, in += nch, out += nch) {
                    for (int c = 0; c < nq; ++c) {
                        float v = in[c];
                        v = std::isfinite(v) ? v : (v > 0 ? 1.0f : 0.0f);
                        // Clamp before scaling so huge values cannot overflow.
                        v = std::clamp(v, -1.0f, 2.0f) * maxv;
                        out[c] = quantize(v + noise(x, y, c), maxv) / maxv;
                    }
                }
            }
        });
    };
    switch (p.method) {
    case DitherMethod::None:
    case DitherMethod::FloydSteinberg:  // handled above
        run([](int, int, int) { return 0.0f; });
        break;
    case DitherMethod::Uniform:
        run([&](int x, int y, int c) {
            uint64_t h = pixel_hash(p.seed, x, y, c);
            return a2 * (unit(h) - 0.5f);
        });
        break;
    case DitherMethod::TPDF:
        run([&](int x, int y, int c) {
            uint64_t h = pixel_hash(p.seed, x, y, c);
            uint64_t h2 = mix(h);
            return a2 * (unit(h) - 0.5f) + a2 * (unit(h2) - 0.5f);
        });
        break;
    case DitherMethod::Ordered:
        run([&](int x, int y, int) {
            float t = (bayer.m[y & 7][x & 7] + 0.5f) / 64.0f;
            return a2 * (t - 0.5f);
        });
        break;
    case DitherMethod::BlueNoise:
        run([&](int x, int y, int c) {
            const int cc = c & 15;
            const int mx = (x + ox[cc]) & (kBlueNoiseSize - 1);
            const int my = (y + oy[cc]) & (kBlueNoiseSize - 1);
            float t = ((*mask)[my * kBlueNoiseSize + mx] + 0.5f)
                      / float(kBlueNoiseSize * kBlueNoiseSize);
            return a2 * (t - 0.5f);
        });
        break;
    }
    return true;
}

}  // namespace hdrfilm
