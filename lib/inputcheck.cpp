// Input checks made before OIIO's decoders (inputcheck.h).
#include "hdrfilm/inputcheck.h"

#include "exr_layout.h"

#include <OpenImageIO/strutil.h>

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

namespace hdrfilm {

using OIIO::Filesystem::IOProxy;

namespace {

// The TIFF 6.0 / BigTIFF layout: an 8- (16-) byte header giving the first
// IFD's offset; an IFD is a count and 12- (20-) byte entries of tag, type,
// count and the value itself when it fits in 4 (8) bytes, else its offset.
struct Tiff {
    IOProxy& in;
    bool big_endian = false, big = false;
    uint64_t size = 0;

    bool read(uint64_t at, void* dst, size_t n)
    {
        return at <= size && n <= size - at && in.pread(dst, n, int64_t(at)) == n;
    }
    uint64_t uint(const unsigned char* p, int n) const
    {
        uint64_t v = 0;
        for (int i = 0; i < n; ++i)
            v |= uint64_t(p[big_endian ? n - 1 - i : i]) << (8 * i);
        return v;
    }
    // The values of an entry (SHORT, LONG or LONG8), or false.
    bool values(const unsigned char* entry, std::vector<uint64_t>& out)
    {
        const int type = int(uint(entry + 2, 2));
        const int width = type == 3 ? 2 : type == 4 ? 4 : type == 16 ? 8 : 0;
        const uint64_t count = uint(entry + 4, big ? 8 : 4);
        const int slot = big ? 8 : 4;
        if (!width || count == 0 || count > size / width)  // more values than bytes
            return false;
        std::vector<unsigned char> raw(size_t(count) * width);
        if (raw.size() <= size_t(slot))
            std::copy(entry + 4 + slot, entry + 4 + slot + raw.size(), raw.begin());
        else if (!read(uint(entry + 4 + slot, slot), raw.data(), raw.size()))
            return false;
        out.resize(size_t(count));
        for (size_t i = 0; i < out.size(); ++i)
            out[i] = uint(raw.data() + i * width, width);
        return true;
    }
};

}  // namespace

bool check_tiff_extent(IOProxy& in, std::string& err)
{
    Tiff t{in};
    t.size = in.size();
    unsigned char h[16];
    if (!t.read(0, h, 8))
        return true;
    t.big_endian = h[0] == 'M';
    t.big = t.uint(h + 2, 2) == 43;
    uint64_t ifd = t.uint(h + 4, 4);
    if (t.big) {
        if (!t.read(0, h, 16))
            return true;
        ifd = t.uint(h + 8, 8);
    }
    const int count_bytes = t.big ? 8 : 2, entry_bytes = t.big ? 20 : 12;
    unsigned char c[8];
    if (!t.read(ifd, c, count_bytes)) {
        err = "truncated TIFF file (its first directory lies past the end)";
        return false;
    }
    const uint64_t entries = t.uint(c, count_bytes);
    if (entries > (t.size - ifd) / entry_bytes) {
        err = "truncated TIFF file (its first directory runs past the end)";
        return false;
    }
    std::vector<unsigned char> dir(size_t(entries) * entry_bytes);
    if (!t.read(ifd + count_bytes, dir.data(), dir.size()))
        return true;
    std::vector<uint64_t> offsets, counts;
    bool have_offsets = false, have_counts = false, tiled = false;
    // The fields an uncompressed block's size follows from (TIFF 6.0,
    // sections 3, 8 and 15), with the standard's defaults where absent.
    uint64_t width = 0, height = 0, bits = 1, compression = 1, spp = 1, rows_per_strip = 0,
             planar = 1, tile_w = 0, tile_h = 0;
    for (uint64_t i = 0; i < entries; ++i) {
        const unsigned char* e = dir.data() + i * entry_bytes;
        const int tag = int(t.uint(e, 2));
        std::vector<uint64_t> v;
        if (tag == 273 || tag == 324) {  // StripOffsets, TileOffsets
            have_offsets = t.values(e, offsets);
            tiled = tag == 324;
        } else if (tag == 279 || tag == 325) {  // StripByteCounts, TileByteCounts
            have_counts = t.values(e, counts);
        } else if (t.values(e, v)) {
            uint64_t* field = tag == 256   ? &width
                              : tag == 257 ? &height
                              : tag == 258 ? &bits  // per sample: the first
                              : tag == 259 ? &compression
                              : tag == 277 ? &spp
                              : tag == 278 ? &rows_per_strip
                              : tag == 284 ? &planar
                              : tag == 322 ? &tile_w
                              : tag == 323 ? &tile_h
                                           : nullptr;
            if (field)
                *field = v[0];
        }
    }
    if (!have_offsets || !have_counts)
        return true;  // the decoder's to judge
    if (offsets.size() != counts.size()) {
        err = "damaged TIFF file (" + std::to_string(offsets.size()) + " block offsets but "
              + std::to_string(counts.size()) + " block sizes)";
        return false;
    }
    for (size_t i = 0; i < offsets.size(); ++i)
        if (offsets[i] > t.size || counts[i] > t.size - offsets[i]) {
            err = "truncated TIFF file (block " + std::to_string(i + 1) + " of "
                  + std::to_string(offsets.size()) + " ends past the end of the file)";
            return false;
        }
    // An uncompressed block holds all its rows: a shorter one would be read
    // as black (OIIO 2.4 fills what libtiff could not read), after
    // allocating the whole image the header claims.
    if (compression == 1 && width > 0 && height > 0 && bits > 0 && bits <= 64 && spp > 0
        && spp <= 65535 && width <= (uint64_t(1) << 32) && height <= (uint64_t(1) << 32)) {
        const uint64_t per_px = planar == 2 ? 1 : spp;  // samples of a block's pixel
        for (size_t i = 0; i < counts.size(); ++i) {
            uint64_t need;
            if (tiled) {
                if (tile_w == 0 || tile_h == 0 || tile_w > (1u << 20) || tile_h > (1u << 20))
                    break;
                need = (tile_w * per_px * bits + 7) / 8 * tile_h;
            } else {
                const uint64_t rps = rows_per_strip == 0 || rows_per_strip > height ? height : rows_per_strip;
                const uint64_t strips = (height + rps - 1) / rps;
                const uint64_t k = i % strips;  // the strip within its plane
                const uint64_t rows = std::min(rps, height - k * rps);
                need = (width * per_px * bits + 7) / 8 * rows;
            }
            if (counts[i] < need) {
                err = "truncated TIFF file (block " + std::to_string(i + 1) + " of "
                      + std::to_string(counts.size()) + " holds " + std::to_string(counts[i])
                      + " bytes, its pixels need " + std::to_string(need) + ")";
                return false;
            }
        }
    }
    return true;
}

bool check_png_extent(IOProxy& in, std::string& err)
{
    // The signature, then chunks of length (4 bytes, big-endian), type (4),
    // data and CRC (4), up to IEND.
    const uint64_t size = in.size();
    uint64_t at = 8;
    for (int n = 0;; ++n) {
        unsigned char h[8];
        if (at > size || size - at < 12 || in.pread(h, 8, int64_t(at)) != 8) {
            err = "truncated PNG file (it ends in chunk " + std::to_string(n + 1) + ")";
            return false;
        }
        const uint64_t len = (uint64_t(h[0]) << 24) | (h[1] << 16) | (h[2] << 8) | h[3];
        if (len > size - at - 12) {
            err = "truncated PNG file (it ends in chunk " + std::to_string(n + 1) + ")";
            return false;
        }
        at += 12 + len;
        if (h[4] == 'I' && h[5] == 'E' && h[6] == 'N' && h[7] == 'D')
            return true;
    }
}

// ---------------------------------------------------------------- OpenEXR
//
// The layout (OpenEXR's "OpenEXR File Layout"): magic, version and flags;
// one header (several for a multi-part file, then an empty one), each a list
// of name\0 type\0 int32 size, value; every part's offset table of uint64
// chunk offsets; the chunks, each a leader ([part,] y or tile x, y, level x,
// y; then int32 data size, or for deep data int64 sample-table, packed and
// unpacked sizes) and its data.  lib/framestream.cpp walks the same layout to
// find where a frame ends in a stream as it reads; this walks a whole input
// (a file, or a frame already in memory) through its IOProxy, before OIIO's
// reader sees it, because that reader does not bound it (inputcheck.h).

namespace {

using OIIO::Strutil::fmt::format;

using exr::sat_add;
using exr::sat_mul;
uint64_t le(const unsigned char* p, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; ++i)
        v |= uint64_t(p[i]) << (8 * i);
    return v;
}
int32_t le_i32(const unsigned char* p) { return int32_t(uint32_t(le(p, 4))); }
int64_t le_i64(const unsigned char* p) { return int64_t(le(p, 8)); }

// Reads that lie inside an input of known size; the header's many small
// reads go through a cached window.  `failed()`: a read inside the input
// failed (an I/O error, which the decoder reports itself).
class Bounded {
public:
    explicit Bounded(IOProxy& in) : m_in(in), m_size(in.size()) {}
    uint64_t size() const { return m_size; }
    bool failed() const { return m_failed; }
    bool read(uint64_t at, void* dst, size_t n, bool cached = false)
    {
        if (at > m_size || n > m_size - at)
            return false;
        if (at >= m_at && n <= m_win.size() && at - m_at <= m_win.size() - n) {
            std::memcpy(dst, m_win.data() + (at - m_at), n);
            return true;
        }
        if (!cached || n > kWindow) {
            if (n == 0 || m_in.pread(dst, n, int64_t(at)) == n)
                return true;
            m_failed = true;
            return false;
        }
        m_at = at;
        m_win.resize(size_t(std::min<uint64_t>(kWindow, m_size - at)));
        if (m_in.pread(m_win.data(), m_win.size(), int64_t(at)) != m_win.size()) {
            m_win.clear();
            m_failed = true;
            return false;
        }
        std::memcpy(dst, m_win.data(), n);
        return true;
    }

private:
    static constexpr size_t kWindow = 64 << 10;
    IOProxy& m_in;
    uint64_t m_size, m_at = 0;
    std::vector<unsigned char> m_win;
    bool m_failed = false;
};

// What a part's header says of its chunks.
struct ExrPart {
    bool tiled = false, deep = false;
    bool have_channels = false, have_window = false, have_tiles = false;
    int compression = -1;
    int32_t win[4] = {0, 0, 0, 0};
    uint64_t tile_w = 0, tile_h = 0;
    int level_mode = 0;
    bool round_up = false;
    int64_t count_attr = -1;
    uint64_t bytes_per_pixel = 0;  // as if no channel were subsampled
    uint64_t width = 0, height = 0;
    uint64_t chunks = 0;
    uint64_t max_chunk = UINT64_MAX;  // the most data one chunk can hold
    uint64_t leader = 0;              // bytes of a chunk's leader
};

}  // namespace

bool check_exr_extent(IOProxy& in, std::string& err)
{
    Bounded b(in);
    // Every refusal: none when a read failed (the decoder says why).
    auto fail = [&](std::string why) {
        if (b.failed())
            return true;
        err = std::move(why);
        return false;
    };
    unsigned char head[8];
    if (!b.read(0, head, 8, true))
        return true;  // not an EXR: detect_format's to say
    const uint32_t version = uint32_t(le(head + 4, 4));
    if ((version & 0xff) != 2)
        return fail(format("unsupported OpenEXR version {}", version & 0xff));
    const uint32_t flags = version & ~0xffu;
    if (flags & ~uint32_t(0x200 | 0x400 | 0x800 | 0x1000))
        return fail(format("unknown OpenEXR version flags 0x{:x}", flags));
    const bool multi = flags & 0x1000;

    uint64_t pos = 8;
    const std::string truncated_header = "truncated OpenEXR file (it ends in the header)";
    // A NUL-terminated string of at most 255 bytes (OpenEXR's long names)
    // before `end`: 1, or 0 if it runs to `end`, or -1 if too long.
    auto read_string = [&](uint64_t& at, uint64_t end, std::string& s) -> int {
        s.clear();
        for (unsigned char c; at < end && b.read(at, &c, 1, true);) {
            ++at;
            if (c == 0)
                return 1;
            if (s.size() == 255)
                return -1;
            s.push_back(char(c));
        }
        return 0;
    };
    std::vector<ExrPart> parts;
    for (;;) {
        if (multi && !parts.empty()) {  // an empty header ends the list
            unsigned char c;
            if (!b.read(pos, &c, 1, true))
                return fail(truncated_header);
            if (c == 0) {
                ++pos;
                break;
            }
        }
        ExrPart p;
        p.tiled = !multi && (flags & 0x200);
        p.deep = !multi && (flags & 0x800);
        std::string name, type;
        for (;;) {
            int r = read_string(pos, b.size(), name);
            if (r <= 0)
                return fail(r < 0 ? "OpenEXR header: an attribute name longer than 255 bytes"
                                  : truncated_header);
            if (name.empty())
                break;
            if ((r = read_string(pos, b.size(), type)) <= 0)
                return fail(r < 0 ? "OpenEXR header: an attribute type longer than 255 bytes"
                                  : truncated_header);
            unsigned char sz[4];
            if (!b.read(pos, sz, 4, true))
                return fail(truncated_header);
            pos += 4;
            const int32_t size = le_i32(sz);
            const std::string shown = format("'{}'", OIIO::Strutil::escape_chars(name));
            if (size < 0)
                return fail(format("OpenEXR header: attribute {} has a negative size", shown));
            if (uint64_t(size) > b.size() - pos)
                return fail(format("truncated OpenEXR file (attribute {} of {} bytes runs past "
                                   "its end at byte {})",
                                   shown, size, b.size()));
            const uint64_t at = pos, end = pos + uint64_t(size);
            pos = end;
            auto bad = [&](const char* what) {
                return fail(format("OpenEXR header: bad {} attribute ({})", shown, what));
            };
            unsigned char v[16];
            auto fixed = [&](size_t n) { return uint64_t(size) == n && b.read(at, v, n, true); };
            // The attributes the chunk layout depends on, and those whose
            // reader allocates by a count inside the value.
            if (name == "channels" && type == "chlist") {
                // name\0, int32 pixel type, uint8 pLinear, 3 reserved, int32
                // x and y sampling; until an empty name.
                uint64_t q = at;
                int count = 0;
                for (std::string ch;; ++count) {
                    if (read_string(q, end, ch) <= 0)
                        return bad("unterminated channel list");
                    if (ch.empty())
                        break;
                    if (end - q < 16 || !b.read(q, v, 16, true))
                        return bad("short channel entry");
                    q += 16;
                    const int32_t pixel_type = le_i32(v);
                    if (pixel_type < 0 || pixel_type > 2)
                        return bad("unknown pixel type");
                    if (le_i32(v + 8) < 1 || le_i32(v + 12) < 1)
                        return bad("sampling below 1");
                    p.bytes_per_pixel += pixel_type == 1 ? 2 : 4;  // HALF : UINT, FLOAT
                }
                if (count == 0)
                    return bad("no channels");
                p.have_channels = true;
            } else if (name == "compression" && type == "compression") {
                if (!fixed(1))
                    return bad("not one byte");
                p.compression = v[0];
                if (p.compression >= exr::kCompressions)
                    return fail(format("unknown OpenEXR compression {}", p.compression));
            } else if (name == "dataWindow" && type == "box2i") {
                if (!fixed(16))
                    return bad("not a box2i");
                for (int i = 0; i < 4; ++i)
                    p.win[i] = le_i32(v + 4 * i);
                p.have_window = true;
            } else if (name == "tiles" && type == "tiledesc") {
                if (!fixed(9))
                    return bad("not a tiledesc");
                p.tile_w = le(v, 4), p.tile_h = le(v + 4, 4);
                p.level_mode = v[8] & 0x0f;
                p.round_up = (v[8] >> 4) == 1;
                if (p.tile_w < 1 || p.tile_h < 1 || p.tile_w > INT32_MAX || p.tile_h > INT32_MAX)
                    return bad("tile size");
                if (p.level_mode > 2 || (v[8] >> 4) > 1)
                    return bad("level mode");
                p.have_tiles = true;
            } else if (name == "chunkCount" && type == "int") {
                if (!fixed(4))
                    return bad("not an int");
                p.count_attr = le_i32(v);
            } else if (name == "type" && type == "string") {
                std::string t(size_t(std::min<int32_t>(size, 64)), '\0');
                if (!b.read(at, t.data(), t.size(), true))
                    return fail(truncated_header);
                if (t != "scanlineimage" && t != "tiledimage" && t != "deepscanline"
                    && t != "deeptile")
                    return fail(format("OpenEXR header: unknown part type '{}'",
                                       OIIO::Strutil::escape_chars(t)));
                p.tiled = t == "tiledimage" || t == "deeptile";
                p.deep = t == "deepscanline" || t == "deeptile";
            } else if (type == "preview") {
                // uint32 width, height, then 4 bytes a pixel: OpenEXR sizes
                // the image by the two numbers.
                if (size < 8 || !b.read(at, v, 8, true)
                    || sat_add(8, sat_mul(4, sat_mul(le(v, 4), le(v + 4, 4)))) != uint64_t(size))
                    return bad("its size is not its width x height");
            } else if (type == "stringvector") {
                // int32 length, then the bytes; each inside the value.
                for (uint64_t q = at; q < end;) {
                    if (end - q < 4 || !b.read(q, v, 4, true))
                        return bad("short string length");
                    const int32_t n = le_i32(v);
                    q += 4;
                    if (n < 0 || uint64_t(n) > end - q)
                        return bad("a string runs past the value");
                    q += uint64_t(n);
                }
            }
        }
        for (auto [have, attr] : {std::pair{p.have_channels, "channels"},
                                  std::pair{p.compression >= 0, "compression"},
                                  std::pair{p.have_window, "dataWindow"}})
            if (!have)
                return fail(format("OpenEXR header has no '{}' attribute", attr));
        if (p.tiled && !p.have_tiles)
            return fail("tiled OpenEXR header has no 'tiles' attribute");
        // OpenEXRCore 3.1 counts the chunks of any part with a 'tiles'
        // attribute as tiles but reads a scanline part by lines per chunk,
        // which it then leaves 0: OIIO 2.4.7 divides by it (SIGFPE).
        if (!p.tiled && p.have_tiles)
            return fail("OpenEXR header: a scanline image with a 'tiles' attribute");
        if (p.win[2] < p.win[0] || p.win[3] < p.win[1])
            return fail(format("OpenEXR data window [{} {} {} {}] is empty", p.win[0], p.win[1],
                               p.win[2], p.win[3]));
        p.width = uint64_t(int64_t(p.win[2]) - p.win[0] + 1);
        p.height = uint64_t(int64_t(p.win[3]) - p.win[1] + 1);
        // The chunks, and the most data one can hold: OpenEXR stores a chunk
        // uncompressed when compression would not make it smaller, so its raw
        // size bounds it; twice that, plus a little, is a margin (as in
        // lib/framestream.cpp).  Deep data has no such bound.
        const exr::Chunks layout = exr::chunks(p.width, p.height, p.bytes_per_pixel, p.compression, p.tiled,
                                               p.tile_w, p.tile_h, p.level_mode, p.round_up);
        p.chunks = layout.count;
        const uint64_t raw = layout.raw_max;
        if (p.tiled) {
            // OpenEXR's readers allocate whole tiles, also where a tile
            // reaches past the data window: a 745-byte 16x12 file with
            // 16000x16000 tiles took 3.1 GB.  A tile may outgrow the
            // image, but not past 64 MiB and twice the image's own size.
            const uint64_t tile = sat_mul(sat_mul(p.bytes_per_pixel, p.tile_w), p.tile_h);
            const uint64_t image = sat_mul(sat_mul(p.bytes_per_pixel, p.width), p.height);
            if (tile > std::max<uint64_t>(uint64_t(64) << 20, sat_mul(image, 2)))
                return fail(format("OpenEXR header: tiles of {}x{} pixels for a {}x{} image",
                                   p.tile_w, p.tile_h, p.width, p.height));
        }
        if (!p.deep)
            p.max_chunk = sat_add(sat_mul(raw, 2), 4096);
        if (p.count_attr >= 0 && uint64_t(p.count_attr) != p.chunks)
            return fail(format("OpenEXR header: chunkCount {} where the image has {} chunks",
                               p.count_attr, p.chunks));
        p.leader = (multi ? 4 : 0) + (p.tiled ? 16 : 4) + (p.deep ? 24 : 4);
        parts.push_back(p);
        if (!multi)
            break;
    }

    // The offset tables, one after another; every chunk lies after them.
    uint64_t table_end = pos, limit = 0;
    for (const ExrPart& p : parts) {
        table_end = sat_add(table_end, sat_mul(p.chunks, 8));
        if (table_end > b.size())
            return fail(parts.size() == 1
                            ? format("truncated OpenEXR file (it ends in the offset table of "
                                     "{} chunks for a {}x{} image)",
                                     p.chunks, p.width, p.height)
                            : format("truncated OpenEXR file (it ends in the offset tables)"));
    }
    // The largest input the headers allow.
    limit = table_end;
    for (const ExrPart& p : parts)
        limit = sat_add(limit, sat_mul(p.chunks, sat_add(p.leader, p.max_chunk)));

    uint64_t table = pos;
    std::vector<unsigned char> offsets;
    for (size_t k = 0; k < parts.size(); ++k) {
        const ExrPart& p = parts[k];
        const std::string of = parts.size() == 1 ? format("of {}", p.chunks)
                                                 : format("of {} in part {}", p.chunks, k + 1);
        for (uint64_t i = 0; i < p.chunks; ++i) {
            const uint64_t in_batch = i % 4096;
            if (in_batch == 0) {  // 4096 offsets at a time
                offsets.resize(size_t(std::min<uint64_t>(4096, p.chunks - i)) * 8);
                if (!b.read(table + 8 * i, offsets.data(), offsets.size()))
                    return fail("truncated OpenEXR file (it ends in the offset table)");
            }
            const uint64_t off = le(offsets.data() + 8 * in_batch, 8);
            if (off < table_end)
                return fail(format("damaged OpenEXR offset table (chunk {} {} at byte {}, "
                                   "before the table's end at byte {})",
                                   i + 1, of, off, table_end));
            if (off >= limit)
                return fail(format("damaged OpenEXR offset table (chunk {} {} at byte {}, past "
                                   "any size the header allows)",
                                   i + 1, of, off));
            unsigned char l[44];
            if (!b.read(off, l, size_t(p.leader)))
                return fail(format("truncated OpenEXR file (chunk {} {} at byte {}, past its "
                                   "end at byte {})",
                                   i + 1, of, off, b.size()));
            uint64_t data;
            if (!p.deep) {
                const int32_t n = le_i32(l + p.leader - 4);
                if (n < 0 || uint64_t(n) > p.max_chunk)
                    return fail(format("damaged OpenEXR file (chunk {} {} claims {} bytes of data)",
                                       i + 1, of, n));
                data = uint64_t(n);
            } else {
                const int64_t t = le_i64(l + p.leader - 24), n = le_i64(l + p.leader - 16),
                              u = le_i64(l + p.leader - 8);
                if (t < 0 || n < 0 || u < 0)
                    return fail(format("damaged OpenEXR file (chunk {} {} claims a negative size)",
                                       i + 1, of));
                data = sat_add(uint64_t(t), uint64_t(n));
            }
            if (sat_add(off + p.leader, data) > b.size())
                return fail(format("truncated OpenEXR file (it ends in chunk {} {})", i + 1, of));
        }
        table += 8 * p.chunks;
    }
    return true;
}

// SMPTE 268M (DPX): the magic ("SDPX" big-endian, "XPDS" little-endian),
// then uint32 fields: the image data's offset (byte 4), the file's size
// (16), the generic and industry headers' sizes (24, 28) and the user
// data's size (32), 2048 bytes of headers in all.  OIIO 2.4.7's DPX reader
// allocates the user data at the size the header gives (a 2,136-byte file
// claiming 775 MB of it peaked at 2.7 GB, found by fuzz_image), so that
// size, and the image's offset, must lie inside the file.
bool check_dpx_extent(IOProxy& in, std::string& err)
{
    const uint64_t size = in.size();
    unsigned char h[36];
    if (size < 2048 || in.pread(h, sizeof h, 0) != sizeof h) {
        err = "truncated DPX file (" + std::to_string(size) + " bytes, less than its 2048-byte header)";
        return false;
    }
    const bool big = h[0] == 'S';
    auto u32 = [&](int at) {
        return big ? (uint32_t(h[at]) << 24) | (uint32_t(h[at + 1]) << 16) | (uint32_t(h[at + 2]) << 8) | h[at + 3]
                   : (uint32_t(h[at + 3]) << 24) | (uint32_t(h[at + 2]) << 16) | (uint32_t(h[at + 1]) << 8) | h[at];
    };
    const uint32_t offset = u32(4), user = u32(32);
    if (user != 0 && user != 0xffffffffu && user > size - 2048) {
        err = "damaged DPX file (its header claims " + std::to_string(user) + " bytes of user data in a file of "
              + std::to_string(size) + ")";
        return false;
    }
    if (offset != 0xffffffffu && offset > size) {
        err = "truncated DPX file (its image data starts at byte " + std::to_string(offset) + ", past its end at "
              + std::to_string(size) + ")";
        return false;
    }
    return true;
}

bool check_extent(const std::string& fmt, IOProxy& in, std::string& err)
{
    if (fmt == "dpx")
        return check_dpx_extent(in, err);
    if (fmt == "tiff")
        return check_tiff_extent(in, err);
    if (fmt == "png")
        return check_png_extent(in, err);
    if (fmt == "openexr")
        return check_exr_extent(in, err);
    return true;
}

LibpngStderr::LibpngStderr(bool on)
{
    if (!on)
        return;
    std::fflush(stderr);
    m_mem = memfd_create("hdrfilm-stderr", MFD_CLOEXEC);
    m_saved = m_mem >= 0 ? dup(2) : -1;
    if (m_saved < 0 || dup2(m_mem, 2) < 0) {
        if (m_saved >= 0)
            close(m_saved);
        if (m_mem >= 0)
            close(m_mem);
        m_saved = m_mem = -1;
    }
}

LibpngStderr::~LibpngStderr()
{
    if (m_saved < 0)
        return;
    std::fflush(stderr);
    dup2(m_saved, 2);
    close(m_saved);
    // Pass on what others wrote meanwhile, line by line, but libpng's.
    std::string text, chunk(4096, '\0');
    for (int64_t at = 0;;) {
        const ssize_t n = pread(m_mem, chunk.data(), chunk.size(), at);
        if (n <= 0)
            break;
        text.append(chunk.data(), size_t(n));
        at += n;
    }
    close(m_mem);
    for (size_t pos = 0; pos < text.size();) {
        size_t nl = text.find('\n', pos);
        const size_t end = nl == std::string::npos ? text.size() : nl + 1;
        const std::string line = text.substr(pos, end - pos);
        if (line.compare(0, 13, "libpng error:") != 0 && line.compare(0, 15, "libpng warning:") != 0)
            (void)!write(2, line.data(), line.size());
        pos = end;
    }
}

}  // namespace hdrfilm
