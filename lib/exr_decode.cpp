// OpenEXR scanline decoding: uncompressed, and ZIP/ZIPS with libdeflate
// (exr_decode.h).
//
// The layout is OpenEXR's ("OpenEXR File Layout", "Technical Introduction"):
// a chunk is its first line's y, its data's size and the data.  Uncompressed
// (NO_COMPRESSION), a chunk is one line, stored as it is.  ZIP_COMPRESSION
// (16 lines a chunk) and ZIPS (1): the data is a zlib stream, or the raw
// lines when packing did not make them smaller.  Inflated, the bytes were
// (1) split into the even- and the odd-numbered bytes, the even ones first,
// and (2) delta-coded, each byte stored as the difference from the one
// before plus 128 (modulo 256).  Each line holds, channel after channel in
// the channel list's (sorted) order, the channel's values for the whole
// line, little-endian.
#include "exr_decode.h"
#include "exr_layout.h"
#include "hdrfilm/parallel.h"

#include <Imath/half.h>
#include <libdeflate.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <string>
#include <vector>

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "OpenEXR data is little-endian");

namespace hdrfilm::exr {

namespace {

struct Channel {
    std::string name;
    int type;      // 1 HALF, 2 FLOAT (0 UINT is left to OpenEXR)
    int dst;       // its index among the spec's channels
    size_t offset; // its values' byte offset within a line
};

struct Layout {
    int xmin = 0, ymin = 0, xmax = -1, ymax = -1;
    int compression = -1;
    std::vector<Channel> channels;
    size_t offsets_at = 0;  // where the offset table starts
};

uint32_t u32(const unsigned char* p)
{
    uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
}

// The header's attributes this decoder needs, or false.
bool parse_header(const unsigned char* b, size_t size, Layout& L)
{
    if (size < 8 || u32(b) != 20000630u)
        return false;
    const uint32_t version = u32(b + 4);
    // Version 2; not tiled (0x200), not deep (0x800), not multi-part (0x1000).
    if ((version & 0xff) != 2 || (version & (0x200 | 0x800 | 0x1000)))
        return false;
    size_t p = 8;
    auto cstr = [&](std::string& out) {
        const void* end = std::memchr(b + p, 0, size - p);
        if (!end)
            return false;
        out.assign(reinterpret_cast<const char*>(b + p),
                   static_cast<const unsigned char*>(end) - (b + p));
        p += out.size() + 1;
        return true;
    };
    bool have_channels = false, have_window = false;
    for (;;) {
        std::string name, type;
        if (p >= size || !cstr(name))
            return false;
        if (name.empty())
            break;
        if (!cstr(type) || size - p < 4)
            return false;
        const uint32_t n = u32(b + p);
        p += 4;
        if (n > size - p)
            return false;
        const unsigned char* v = b + p;
        if (name == "channels" && type == "chlist") {
            size_t q = 0;
            while (q < n && v[q] != 0) {
                const void* end = std::memchr(v + q, 0, n - q);
                if (!end)
                    return false;
                Channel c;
                c.name.assign(reinterpret_cast<const char*>(v + q),
                              static_cast<const unsigned char*>(end) - (v + q));
                q += c.name.size() + 1;
                if (n - q < 16)
                    return false;
                c.type = int(u32(v + q));
                const uint32_t xs = u32(v + q + 8), ys = u32(v + q + 12);
                if ((c.type != 1 && c.type != 2) || xs != 1 || ys != 1)
                    return false;
                q += 16;
                L.channels.push_back(c);
            }
            have_channels = !L.channels.empty();
        } else if (name == "compression" && type == "compression" && n == 1) {
            L.compression = v[0];
        } else if (name == "dataWindow" && type == "box2i" && n == 16) {
            int w[4];
            std::memcpy(w, v, 16);
            L.xmin = w[0], L.ymin = w[1], L.xmax = w[2], L.ymax = w[3];
            have_window = L.xmax >= L.xmin && L.ymax >= L.ymin;
        }
        p += n;
    }
    L.offsets_at = p;
    return have_channels && have_window
           && (L.compression == 0 || L.compression == 2 || L.compression == 3);
}

// One line's values of a channel into every nch-th float of `out`.
template <int kType>
void scatter(const unsigned char* v, int64_t width, int nch, float* out)
{
    for (int64_t x = 0; x < width; ++x, out += nch) {
        float f;
        if constexpr (kType == 2) {
            std::memcpy(&f, v + 4 * x, 4);
        } else {
            uint16_t bits;
            std::memcpy(&bits, v + 2 * x, 2);
            Imath::half h;
            h.setBits(bits);
            f = float(h);
        }
        *out = f;  // a float store: it cannot alias the loop's counters
    }
}

}  // namespace

void unpredict(unsigned char* in, size_t n, unsigned char* out)
{
    // (2) undone: in[i] = in[i-1] + in[i] - 128, a running sum of the bytes
    // less 128 each (modulo 256), with in[0] as it is.  A byte's sum hangs
    // on the one before, one add per byte in turn; 16 bytes at a time, a
    // vector's sums take four shifted adds (a prefix sum in log steps) and
    // only the carry from the vector before waits on it.  The same sums.
    size_t i = 0;
    unsigned char carry = 128;  // in[0] is stored as it is: its "less 128" undone
#if defined(__SSE2__)
    const __m128i bias = _mm_set1_epi8(char(0x80));
    __m128i c = _mm_set1_epi8(char(carry));
    for (; i + 16 <= n; i += 16) {
        __m128i v = _mm_xor_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i)), bias);
        v = _mm_add_epi8(v, _mm_slli_si128(v, 1));
        v = _mm_add_epi8(v, _mm_slli_si128(v, 2));
        v = _mm_add_epi8(v, _mm_slli_si128(v, 4));
        v = _mm_add_epi8(v, _mm_slli_si128(v, 8));
        // The vector's own total, in every byte, for the next carry.
        __m128i t = _mm_srli_si128(v, 15);
        t = _mm_unpacklo_epi8(t, t);
        t = _mm_unpacklo_epi16(t, t);
        t = _mm_shuffle_epi32(t, 0);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(in + i), _mm_add_epi8(v, c));
        c = _mm_add_epi8(c, t);
    }
    carry = static_cast<unsigned char>(_mm_cvtsi128_si32(c));
#endif
    for (; i < n; ++i) {
        carry = static_cast<unsigned char>(carry + in[i] - 128);
        in[i] = carry;
    }
    // (1) undone: the even-numbered bytes are the first half.
    const unsigned char* even = in;
    const unsigned char* odd = in + (n + 1) / 2;
    size_t k = 0;
    for (; k + 1 < n; k += 2)
        out[k] = *even++, out[k + 1] = *odd++;
    if (k < n)
        out[k] = *even;
}

bool decode_scanlines(const unsigned char* bytes, size_t size, const OIIO::ImageSpec& spec,
                      float* pixels, int nthreads)
{
    Layout L;
    if (!parse_header(bytes, size, L))
        return false;
    const int64_t width = int64_t(L.xmax) - L.xmin + 1, height = int64_t(L.ymax) - L.ymin + 1;
    const int nch = spec.nchannels;
    if (spec.x != L.xmin || spec.y != L.ymin || spec.width != width || spec.height != height
        || spec.depth != 1 || spec.tile_width > 0 || int(L.channels.size()) != nch)
        return false;
    // Each of the file's channels to the spec's channel of the same name.
    std::vector<bool> used(nch, false);
    size_t row_bytes = 0;
    for (Channel& c : L.channels) {
        c.dst = -1;
        for (int i = 0; i < nch; ++i)
            if (!used[i] && spec.channel_name(i) == c.name)
                c.dst = i;
        if (c.dst < 0)
            return false;
        used[c.dst] = true;
        c.offset = row_bytes;
        row_bytes += size_t(width) * (c.type == 1 ? 2 : 4);
    }
    const bool packed_format = L.compression != 0;
    const int lines = kLinesPerChunk[L.compression];
    const uint64_t nchunks = (uint64_t(height) + lines - 1) / lines;
    if (L.offsets_at > size || nchunks > (size - L.offsets_at) / 8)
        return false;

    std::atomic<bool> ok{true};
    parallel_chunks(0, int64_t(nchunks), nthreads, [&](int64_t k0, int64_t k1) {
        std::unique_ptr<libdeflate_decompressor, void (*)(libdeflate_decompressor*)> inflater(
            packed_format ? libdeflate_alloc_decompressor() : nullptr, libdeflate_free_decompressor);
        if (packed_format && !inflater) {
            ok = false;
            return;
        }
        const size_t raw_max = packed_format ? row_bytes * size_t(std::min<int64_t>(lines, height)) : 0;
        std::vector<unsigned char> inflated(raw_max), data(raw_max);
        for (int64_t k = k0; k < k1 && ok; ++k) {
            uint64_t at;
            std::memcpy(&at, bytes + L.offsets_at + 8 * size_t(k), 8);
            if (at > size || size - at < 8) {
                ok = false;
                return;
            }
            int32_t y, packed;
            std::memcpy(&y, bytes + at, 4);
            std::memcpy(&packed, bytes + at + 4, 4);
            const int64_t y0 = L.ymin + k * lines;
            const int64_t n = std::min<int64_t>(lines, L.ymax - y0 + 1);
            const size_t raw = row_bytes * size_t(n);
            // Uncompressed, a chunk's data is its line; packed, at most its lines.
            if (y != y0 || packed <= 0 || uint64_t(packed) > size - at - 8 || size_t(packed) > raw
                || (!packed_format && size_t(packed) != raw)) {
                ok = false;
                return;
            }
            const unsigned char* src = bytes + at + 8;
            const unsigned char* lines_data = src;  // stored raw
            if (size_t(packed) < raw) {
                size_t got = 0;
                if (libdeflate_zlib_decompress(inflater.get(), src, size_t(packed), inflated.data(),
                                               raw, &got)
                        != LIBDEFLATE_SUCCESS
                    || got != raw) {
                    ok = false;
                    return;
                }
                unpredict(inflated.data(), raw, data.data());
                lines_data = data.data();
            }
            for (int64_t j = 0; j < n; ++j) {
                const unsigned char* line = lines_data + size_t(j) * row_bytes;
                float* out = pixels + size_t(y0 - L.ymin + j) * size_t(width) * nch;
                for (const Channel& c : L.channels) {
                    if (c.type == 2)
                        scatter<2>(line + c.offset, width, nch, out + c.dst);
                    else
                        scatter<1>(line + c.offset, width, nch, out + c.dst);
                }
            }
        }
    });
    return ok;
}

}  // namespace hdrfilm::exr
