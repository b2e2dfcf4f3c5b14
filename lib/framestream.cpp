// Frames of a multi-frame stream.  See framestream.h.
#include "hdrfilm/framestream.h"

#include "exr_layout.h"

#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <poll.h>
#include <unistd.h>

namespace hdrfilm {

using OIIO::Strutil::fmt::format;

namespace {

constexpr size_t kScratch = size_t(256) << 10;  // bytes per read(2) at most
constexpr size_t kMinGrowth = size_t(64) << 10;
constexpr size_t kMaxPfmHeader = 4096;

using exr::sat_add;
using exr::sat_mul;

uint32_t get_u32(const unsigned char* p)
{
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
// Where a PNG file of `size` bytes ends: past its IEND chunk (PNG spec
// 5.3: chunks of a 4-byte big-endian length, a 4-byte type, the data and a
// 4-byte CRC, after the 8-byte signature).  0 when the chunks do not reach
// an IEND within `size` (the decoder then says what is wrong).
size_t png_end(const unsigned char* p, size_t size)
{
    size_t at = 8;
    while (at + 12 <= size) {
        const uint64_t len = uint64_t(p[at]) << 24 | uint64_t(p[at + 1]) << 16
                             | uint64_t(p[at + 2]) << 8 | p[at + 3];
        const uint64_t next = uint64_t(at) + 12 + len;
        if (next > size)
            return 0;
        if (memcmp(p + at + 4, "IEND", 4) == 0)
            return size_t(next);
        at = size_t(next);
    }
    return 0;
}

int32_t get_i32(const unsigned char* p)
{
    uint32_t u = get_u32(p);
    int32_t i;
    memcpy(&i, &u, sizeof(i));
    return i;
}
uint64_t get_u64(const unsigned char* p)
{
    return uint64_t(get_u32(p)) | uint64_t(get_u32(p + 4)) << 32;
}

// Untrusted text for a one-line message: printable ASCII, others as \xNN,
// at most 40 characters.
std::string printable(const std::string& s)
{
    std::string out;
    for (unsigned char c : s.substr(0, 40)) {
        if (c >= 0x20 && c < 0x7f)
            out.push_back(char(c));
        else
            out += format("\\x{:02x}", c);
    }
    return s.size() > 40 ? out + "..." : out;
}

bool is_space(unsigned char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

}  // namespace

// The state of one frame being read: its buffer, what is known of its size,
// and the reading primitive.
struct FrameParse {
    FrameReader& r;
    std::vector<unsigned char>& buf;
    // A lower bound of the frame's size, if the data is valid: the buffer's
    // capacity grows geometrically but never past it (0 = unknown).
    uint64_t expect = 0;
    std::string why;  // the reason, without the "frame N (byte M): " part

    // Ensures at least `n` bytes of the frame are held, reading at most
    // `n + ahead` in all.  1 = held, 0 = the input ended first (the buffer
    // has what came), -1 = read error (`why` set).
    int need(uint64_t n, uint64_t ahead = 0)
    {
        const uint64_t goal = sat_add(n, ahead);
        while (buf.size() < n) {
            const size_t have = buf.size();
            const size_t want = size_t(std::min<uint64_t>(goal - have, kScratch));
            long got = r.raw_read(r.m_scratch.data(), want);
            if (got < 0) {
                why = std::string("cannot read: ") + strerror(errno);
                return -1;
            }
            if (got == 0)
                return 0;
            grow(have + size_t(got));
            buf.insert(buf.end(), r.m_scratch.data(), r.m_scratch.data() + got);
        }
        return 1;
    }

    // Capacity for `m` bytes: doubling (so copies stay linear), capped at
    // what the frame is known to hold, never more than twice what came.
    void grow(size_t m)
    {
        const size_t cap = buf.capacity();
        if (m <= cap)
            return;
        uint64_t next = std::max<uint64_t>(uint64_t(cap) * 2, kMinGrowth);
        if (expect > 0)
            next = std::min<uint64_t>(next, std::max<uint64_t>(expect, m));
        next = std::min<uint64_t>(next, uint64_t(m) * 2);
        buf.reserve(size_t(std::max<uint64_t>(next, m)));
    }

    int fail(std::string reason)
    {
        why = std::move(reason);
        return -1;
    }

    int read_exr();
    int read_pfm();
    int read_rest();
};

FrameReader::FrameReader(int fd, std::string prefix, const ReadOptions& opt)
    : m_fd(fd), m_prefix(std::move(prefix)), m_opt(opt), m_scratch(kScratch)
{
}

long FrameReader::raw_read(unsigned char* dst, size_t size)
{
    if (size == 0)
        return 0;
    if (m_prefix_used < m_prefix.size()) {
        size_t n = std::min(size, m_prefix.size() - m_prefix_used);
        memcpy(dst, m_prefix.data() + m_prefix_used, n);
        m_prefix_used += n;
        if (m_prefix_used == m_prefix.size())
            std::string().swap(m_prefix);
        return long(n);
    }
    for (;;) {
        ssize_t n = ::read(m_fd, dst, size);
        if (n >= 0)
            return long(n);
        if (errno == EINTR)
            continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) {  // a non-blocking descriptor
            pollfd p{m_fd, POLLIN, 0};
            if (::poll(&p, 1, -1) >= 0 || errno == EINTR)
                continue;
        }
        return -1;
    }
}

int FrameParse::read_exr()
{
    const uint32_t version = get_u32(buf.data() + 4);
    if ((version & 0xff) != 2)
        return fail(format("unsupported OpenEXR version {}", version & 0xff));
    const uint32_t flags = version & ~0xffu;
    if (flags & 0x1000)
        return fail("multi-part OpenEXR files are not supported (one part per frame)");
    if (flags & 0x800)
        return fail("deep OpenEXR files are not supported");
    if (flags & ~uint32_t(0x200 | 0x400))
        return fail(format("unknown OpenEXR version flags 0x{:x}", flags));
    const bool tiled = flags & 0x200;

    // The header: name\0 type\0 int32 size, value; until an empty name.  Any
    // valid file has at least 17 more bytes after each header byte (the
    // closing null, one offset, one chunk header), so reading up to 16
    // bytes ahead never takes a byte of the next frame.
    uint64_t pos = 8;
    auto truncated_header = [&] { return fail("truncated OpenEXR file (ends in the header)"); };
    auto read_string = [&](std::string& s, const char* what) -> int {
        s.clear();
        for (;;) {
            if (pos >= 8 + FrameReader::kMaxExrHeader)
                return fail(format("OpenEXR header over {} MiB", FrameReader::kMaxExrHeader >> 20));
            int ok = need(pos + 1, 16);
            if (ok < 0)
                return -1;
            if (ok == 0)
                return truncated_header();
            unsigned char c = buf[pos++];
            if (c == 0)
                return 1;
            if (s.size() == 255)
                return fail(format("OpenEXR header: {} longer than 255 bytes", what));
            s.push_back(char(c));
        }
    };

    bool have_channels = false, have_compression = false, have_window = false,
         have_tiles = false, have_count = false;
    uint64_t bytes_per_pixel = 0;
    int nchannels = 0;
    int compression = -1;
    int32_t win[4] = {0, 0, 0, 0};
    uint32_t tile_w = 0, tile_h = 0;
    int level_mode = 0;
    bool round_up = false;
    int32_t chunk_count_attr = 0;
    std::string name, type;
    for (;;) {
        if (int ok = read_string(name, "an attribute name"); ok <= 0)
            return ok < 0 ? -1 : truncated_header();
        if (name.empty())
            break;
        if (int ok = read_string(type, "an attribute type"); ok <= 0)
            return ok < 0 ? -1 : truncated_header();
        int ok = need(pos + 4, 16);
        if (ok <= 0)
            return ok < 0 ? -1 : truncated_header();
        const int32_t size = get_i32(buf.data() + pos);
        pos += 4;
        if (size < 0)
            return fail(format("OpenEXR header: attribute '{}' has a negative size",
                               printable(name)));
        if (pos + uint64_t(size) > 8 + FrameReader::kMaxExrHeader)
            return fail(format("OpenEXR header over {} MiB", FrameReader::kMaxExrHeader >> 20));
        ok = need(pos + uint64_t(size), 16);
        if (ok <= 0)
            return ok < 0 ? -1 : truncated_header();
        const unsigned char* v = buf.data() + pos;
        auto bad = [&](const char* what) {
            return fail(format("OpenEXR header: bad '{}' attribute ({})", printable(name), what));
        };
        if (name == "channels") {
            if (type != "chlist")
                return bad("not a chlist");
            // name\0, int32 pixel type, uint8 pLinear, 3 reserved, int32
            // x sampling, int32 y sampling; until an empty name.
            size_t at = 0, count = 0;
            for (;;) {
                const void* nul = at < size_t(size) ? memchr(v + at, 0, size_t(size) - at) : nullptr;
                if (!nul)
                    return bad("unterminated channel list");
                const size_t len = size_t(static_cast<const unsigned char*>(nul) - (v + at));
                at += len + 1;
                if (len == 0)
                    break;
                if (at + 16 > size_t(size))
                    return bad("short channel entry");
                const int32_t pixel_type = get_i32(v + at);
                const int32_t xs = get_i32(v + at + 8), ys = get_i32(v + at + 12);
                if (pixel_type < 0 || pixel_type > 2)
                    return bad(format("pixel type {}", pixel_type).c_str());
                if (xs < 1 || ys < 1)
                    return bad("sampling below 1");
                bytes_per_pixel += pixel_type == 1 ? 2 : 4;  // HALF : UINT, FLOAT
                at += 16;
                ++count;
            }
            if (count == 0)
                return bad("no channels");
            have_channels = true;
            nchannels = int(std::min<size_t>(count, size_t(INT32_MAX)));
        } else if (name == "compression") {
            if (type != "compression" || size != 1)
                return bad("not one byte");
            compression = v[0];
            if (compression >= exr::kCompressions)
                return fail(format("unknown OpenEXR compression {}", compression));
            have_compression = true;
        } else if (name == "dataWindow") {
            if (type != "box2i" || size != 16)
                return bad("not a box2i");
            for (int i = 0; i < 4; ++i)
                win[i] = get_i32(v + 4 * i);
            have_window = true;
        } else if (name == "tiles") {
            if (type != "tiledesc" || size != 9)
                return bad("not a tiledesc");
            tile_w = get_u32(v);
            tile_h = get_u32(v + 4);
            level_mode = v[8] & 0x0f;
            const int rounding = v[8] >> 4;
            if (tile_w < 1 || tile_h < 1 || tile_w > 0x7fffffffu || tile_h > 0x7fffffffu)
                return bad("tile size");
            if (level_mode > 2 || rounding > 1)
                return bad("level mode");
            round_up = rounding == 1;
            have_tiles = true;
        } else if (name == "chunkCount") {
            if (type != "int" || size != 4)
                return bad("not an int");
            chunk_count_attr = get_i32(v);
            have_count = true;
        } else if (name == "type") {
            std::string t(reinterpret_cast<const char*>(v), size_t(size));
            if (t == "deepscanline" || t == "deeptile")
                return fail("deep OpenEXR files are not supported");
            if (t != "scanlineimage" && t != "tiledimage")
                return fail(format("OpenEXR header: unknown part type '{}'", printable(t)));
        }
        pos += uint64_t(size);
    }
    const uint64_t header_end = pos;

    for (auto [have, attr] : {std::pair{have_channels, "channels"},
                              std::pair{have_compression, "compression"},
                              std::pair{have_window, "dataWindow"}})
        if (!have)
            return fail(format("OpenEXR header has no '{}' attribute", attr));
    if (tiled && !have_tiles)
        return fail("tiled OpenEXR header has no 'tiles' attribute");
    if (win[2] < win[0] || win[3] < win[1])
        return fail(format("OpenEXR data window [{} {} {} {}] is empty", win[0], win[1],
                           win[2], win[3]));
    const uint64_t width = uint64_t(int64_t(win[2]) - win[0] + 1);
    const uint64_t height = uint64_t(int64_t(win[3]) - win[1] + 1);
    // --max-pixels and --max-memory from the header, before the frame's
    // data is read into memory.
    if (std::string why; !frame_allowed(int64_t(width), int64_t(height), nchannels, r.m_opt, why))
        return fail(why);

    // The chunks: how many, the size of a chunk's header, and the most data
    // one chunk can need.  OpenEXR stores a chunk uncompressed when
    // compression would not make it smaller, so the uncompressed size
    // bounds the data; twice that, plus a little, is a margin.
    const exr::Chunks layout = exr::chunks(width, height, bytes_per_pixel, compression, tiled, tile_w,
                                           tile_h, level_mode, round_up);
    uint64_t chunks = layout.count;
    const uint64_t raw_max = layout.raw_max;
    const int nx = layout.levels_x, ny = layout.levels_y;
    const uint64_t chunk_header = tiled ? 20 : 8;
    const uint64_t max_chunk = sat_add(sat_mul(raw_max, 2), 4096);
    if (have_count) {
        // What OpenEXR itself reads as the table's length when present; a
        // chunk holds at least one pixel.
        if (chunk_count_attr < 1 || uint64_t(chunk_count_attr) > chunks)
            return fail(format("OpenEXR header: chunkCount {} where the image has {} chunks",
                               chunk_count_attr, chunks));
        chunks = uint64_t(chunk_count_attr);
    }

    // The offset table.  The first chunk's header follows it.
    const uint64_t table_end = header_end + 8 * chunks;
    expect = sat_add(table_end, chunk_header * chunks);
    if (int ok = need(table_end, chunk_header); ok <= 0)
        return ok < 0 ? -1 : fail("truncated OpenEXR file (ends in the offset table)");
    // The largest size the header allows.
    const uint64_t limit = sat_add(table_end, sat_mul(chunks, chunk_header + max_chunk));
    std::vector<std::pair<uint64_t, uint64_t>> order;  // (offset, table index)
    order.reserve(size_t(chunks));
    for (uint64_t i = 0; i < chunks; ++i) {
        const uint64_t off = get_u64(buf.data() + header_end + 8 * i);
        if (off < table_end)
            return fail(format("damaged OpenEXR offset table (chunk {} at byte {}, before "
                               "the table's end at byte {})",
                               i + 1, off, table_end));
        if (off >= limit)
            return fail(format("damaged OpenEXR offset table (chunk {} at byte {}, past "
                               "any size the header allows)",
                               i + 1, off));
        order.emplace_back(off, i);
    }
    std::sort(order.begin(), order.end());
    const uint64_t last_header_end = sat_add(order.back().first, chunk_header);
    expect = last_header_end;

    // The chunks in the order they lie, each read through its header.  Up
    // to the last chunk's header every byte is the frame's (if its table is
    // right; if not, the frame fails anyway): reading ahead up to there
    // takes a pipe's data in reads of up to kScratch, not one a chunk.
    uint64_t end = table_end;
    for (size_t k = 0; k < order.size(); ++k) {
        const uint64_t off = order[k].first;
        if (off < end)
            return fail(format("damaged OpenEXR file (chunk {} of {} at byte {} overlaps the "
                               "one before, which ends at byte {})",
                               k + 1, chunks, off, end));
        const uint64_t header_at = off + chunk_header;
        if (int ok = need(header_at, last_header_end > header_at ? last_header_end - header_at : 0);
            ok <= 0) {
            if (ok < 0)
                return -1;
            const uint64_t in = buf.size() < off ? k : k + 1;
            return fail(format("truncated OpenEXR file (ends in chunk {} of {})",
                               std::max<uint64_t>(in, 1), chunks));
        }
        const unsigned char* h = buf.data() + off;
        if (!tiled) {
            const int32_t y = get_i32(h);
            if (y < win[1] || y > win[3])
                return fail(format("damaged OpenEXR file (chunk {} of {} is for line {}, "
                                   "outside the data window)",
                                   k + 1, chunks, y));
        } else {
            const int32_t dx = get_i32(h), dy = get_i32(h + 4);
            const int32_t lx = get_i32(h + 8), ly = get_i32(h + 12);
            if (dx < 0 || dy < 0 || lx < 0 || ly < 0 || lx >= nx || ly >= ny
                || (level_mode == 1 && lx != ly))
                return fail(format("damaged OpenEXR file (chunk {} of {} is for tile {},{} "
                                   "of level {},{}, which the image does not have)",
                                   k + 1, chunks, dx, dy, lx, ly));
        }
        const int32_t size = get_i32(h + chunk_header - 4);
        if (size <= 0 || uint64_t(size) > max_chunk)
            return fail(format("damaged OpenEXR file (chunk {} of {} claims {} bytes of data)",
                               k + 1, chunks, size));
        end = off + chunk_header + uint64_t(size);
        if (k + 1 == order.size())
            expect = end;
    }
    if (int ok = need(end); ok <= 0)
        return ok < 0 ? -1
                      : fail(format("truncated OpenEXR file (ends in chunk {} of {})", chunks,
                                    chunks));
    return 1;
}

int FrameParse::read_pfm()
{
    // A valid file has at least 4 bytes (one float) after its header, so
    // reading up to 4 bytes ahead inside it never takes a byte of the next
    // frame.
    size_t pos = 2;
    auto at = [&](size_t i) -> int {  // 1 = buf[i] held
        if (i >= kMaxPfmHeader)
            return fail("PFM header too long");
        int ok = need(i + 1, 4);
        if (ok == 0)
            return fail("truncated PFM file (ends in the header)");
        return ok;
    };
    // Whitespace and '#' comments (to the end of the line), then a token.
    auto token = [&](std::string& t) -> int {
        t.clear();
        for (;;) {
            if (int ok = at(pos); ok <= 0)
                return ok;
            if (is_space(buf[pos]))
                ++pos;
            else if (buf[pos] == '#') {
                while (true) {
                    if (int ok = at(pos); ok <= 0)
                        return ok;
                    if (buf[pos++] == '\n')
                        break;
                }
            } else
                break;
        }
        for (;;) {
            if (int ok = at(pos); ok <= 0)
                return ok;
            if (is_space(buf[pos]) || buf[pos] == '#')
                return 1;
            if (t.size() > 64)
                return fail("PFM header: a value longer than 64 characters");
            t.push_back(char(buf[pos++]));
        }
    };
    auto integer = [](const std::string& t, int64_t& v) {
        if (t.empty() || t.size() > 10 || t.find_first_not_of("0123456789") != std::string::npos)
            return false;
        v = std::stoll(t);
        return v >= 1 && v <= std::numeric_limits<int>::max();
    };
    std::string tw, th, ts;
    int64_t w = 0, h = 0;
    if (int ok = token(tw); ok <= 0)
        return ok;
    if (int ok = token(th); ok <= 0)
        return ok;
    if (int ok = token(ts); ok <= 0)
        return ok;
    if (!integer(tw, w) || !integer(th, h))
        return fail(format("PFM header: bad size '{} {}'", printable(tw), printable(th)));
    char* tail = nullptr;
    const double scale = std::strtod(ts.c_str(), &tail);
    if (ts.empty() || *tail || !std::isfinite(scale) || scale == 0)
        return fail(format("PFM header: bad scale '{}'", printable(ts)));
    // Exactly one whitespace byte ends the header (at(pos) holds it).
    if (!is_space(buf[pos]))
        return fail("PFM header: no whitespace after the scale");
    const size_t header = pos + 1;
    const int nch = buf[1] == 'F' ? 3 : 1;
    if (std::string why; !frame_allowed(w, h, nch, r.m_opt, why))  // before the data is read
        return fail(why);
    const uint64_t total = header + uint64_t(w) * uint64_t(h) * nch * 4;
    expect = total;
    if (int ok = need(total); ok <= 0)
        return ok < 0 ? -1
                      : fail(format("truncated PFM file ({} of {} bytes)", buf.size(), total));
    return 1;
}

int FrameParse::read_rest()
{
    for (;;) {
        const size_t have = buf.size();
        int ok = need(uint64_t(have) + 1, kScratch - 1);
        if (ok < 0)
            return -1;
        if (ok == 0)
            return 1;
    }
}

int FrameReader::next(FrameBytes& f, std::string& err)
{
    if (m_state <= 0 || m_whole_input) {
        if (m_state < 0)
            err = m_error;
        return m_state < 0 ? -1 : 0;
    }
    f.bytes.clear();
    f.format.clear();
    const size_t capacity_before = f.bytes.capacity();
    f.index = m_index + 1;
    f.offset = m_pos;
    FrameParse p{*this, f.bytes, 0, {}};
    auto failed = [&]() {
        m_state = -1;
        m_error = format("frame {} (byte {}): {}", f.index, f.offset, p.why);
        err = m_error;
        f.bytes.clear();
        return -1;
    };

    // Eight bytes tell every format apart, and every OpenEXR or PFM file has
    // more than eight.
    int ok = p.need(8);
    if (ok < 0)
        return failed();
    if (f.bytes.empty()) {
        m_state = 0;
        return 0;
    }
    const std::string fmt = detect_format(f.bytes.data(), f.bytes.size());
    if (fmt == "openexr" && f.bytes.size() < 8) {
        p.why = "truncated OpenEXR file (ends in the header)";
        return failed();
    }
    if (fmt == "openexr")
        ok = p.read_exr();
    else if (fmt == "pfm")
        ok = p.read_pfm();
    else if (fmt.empty()) {
        p.why = f.index == 1 ? "not an image (unrecognised data: expected OpenEXR, Radiance "
                               "HDR, PFM, TIFF, PNG, JPEG, PNM or DPX)"
                             : "not an OpenEXR or PFM frame (garbage between frames?)";
        return failed();
    } else if (f.index > 1) {
        p.why = format("a {} file after other frames (only OpenEXR and PFM frames can be "
                       "concatenated)",
                       fmt);
        return failed();
    } else {
        ok = p.read_rest();
        m_whole_input = true;
        // Only EXR and PFM frames end where their header says; a PNG does
        // too (its IEND), so what follows one is not lost without a word.
        if (ok > 0 && fmt == "png") {
            const size_t end = png_end(f.bytes.data(), f.bytes.size());
            if (end > 0 && end < f.bytes.size()) {
                const bool another = f.bytes.size() - end >= 8
                                     && memcmp(f.bytes.data() + end, f.bytes.data(), 8) == 0;
                p.why = another ? format("several PNG images (the second at byte {}): a stream "
                                         "of several frames is OpenEXR or PFM",
                                         end)
                                : format("{} byte{} after the PNG image's end (byte {})",
                                         f.bytes.size() - end, f.bytes.size() - end == 1 ? "" : "s",
                                         end);
                return failed();
            }
        }
    }
    if (ok < 0)
        return failed();
    // Growth while the header was read can pass a small frame's size; past
    // the header it never does.
    if (!m_whole_input && f.bytes.capacity() > capacity_before
        && f.bytes.capacity() > f.bytes.size())
        f.bytes.shrink_to_fit();
    f.format = fmt;
    m_index = f.index;
    m_pos += int64_t(f.bytes.size());
    return 1;
}

}  // namespace hdrfilm
