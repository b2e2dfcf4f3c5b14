// Uncompressed scanline OpenEXR written straight into a pipe.
//
// OpenEXR writes a file's offset table (one uint64 per chunk, just after
// the header) as zeros first and fills it in when the file is closed, by
// seeking back (Imf::ScanLineOutputFile's destructor).  A pipe cannot seek,
// so the stream writer used to encode each frame into memory and then
// write it: a second copy of the frame, the size of the frame itself
// (docs/scale.md).
//
// For the stream between tools (uncompressed, scanline, increasing y: the
// default) the table is known before any pixel is written: each chunk is
// one scanline (OpenEXR's NO_COMPRESSION has one line per chunk) of a
// fixed size, 4 bytes of y, 4 of the data size, then width x the bytes of
// every channel; the chunks follow the table in order.  So this proxy
// holds the header until its end (the null byte after the last attribute),
// writes it with the table it has worked out, and from there on passes
// OpenEXR's writes straight to the descriptor.  When OpenEXR seeks back and
// writes the real table, it is compared with the one sent; every chunk's
// y and size fields are compared as they pass.  A difference (which the
// tests show does not happen) fails the write, so the reader sees a cut
// frame, never a wrong one.  The chunks go out in writes of up to 1 MiB,
// and the frame's last byte with them: the tool downstream has the whole
// frame as soon as OpenEXR has written it.
#include "exr_pipe.h"

#include <OpenImageIO/fmath.h>

#include <algorithm>
#include <cstring>

using namespace OIIO;

namespace hdrfilm {

bool write_all(int fd, const unsigned char* data, size_t size, std::string& err);

ExrPipeProxy::ExrPipeProxy(int fd, int64_t ybegin, int64_t nlines, int64_t line_bytes)
    : Filesystem::IOProxy("", Write)
    , m_fd(fd)
    , m_ybegin(ybegin)
    , m_nlines(nlines)
    , m_line_bytes(line_bytes)
{
}

// The end of an OpenEXR header in `h`, or 0 while it is incomplete: magic
// and version (8 bytes), then attributes (name\0 type\0 int32 size, value)
// until an empty name.
static size_t header_end(const std::vector<unsigned char>& h)
{
    size_t p = 8;
    while (p < h.size()) {
        if (h[p] == 0)
            return p + 1;
        auto name_end = std::find(h.begin() + long(p), h.end(), 0);
        if (name_end == h.end())
            return 0;
        auto type_end = std::find(name_end + 1, h.end(), 0);
        if (type_end == h.end() || size_t(h.end() - type_end) < 5)
            return 0;
        const unsigned char* s = &*(type_end + 1);
        const uint32_t size = uint32_t(s[0]) | (uint32_t(s[1]) << 8) | (uint32_t(s[2]) << 16)
                              | (uint32_t(s[3]) << 24);
        p = size_t(type_end - h.begin()) + 5 + size;
    }
    return 0;
}

uint64_t ExrPipeProxy::chunk_offset(int64_t i) const
{
    return uint64_t(m_table_pos) + 8 * uint64_t(m_nlines) + uint64_t(i) * uint64_t(8 + m_line_bytes);
}

bool ExrPipeProxy::fail(const std::string& why)
{
    if (m_error_text.empty())
        m_error_text = why;
    m_failed = true;
    return false;
}

bool ExrPipeProxy::check_chunk_fields(const unsigned char* data, size_t size, int64_t pos)
{
    // The y and size fields of the chunks this write covers, byte by byte
    // against what the table promised.
    const int64_t data_start = m_table_pos + 8 * m_nlines, step = 8 + m_line_bytes;
    const int64_t begin = pos - data_start, end = begin + int64_t(size);
    for (int64_t chunk = begin / step; chunk * step < end; ++chunk) {
        // The chunk's 8 field bytes that fall inside this write.
        for (int64_t within = 0; within < 8; ++within) {
            const int64_t at = chunk * step + within;
            if (at < begin || at >= end)
                continue;
            if (chunk >= m_nlines)
                return fail("OpenEXR wrote past the frame's last chunk");
            const uint32_t want = within < 4 ? uint32_t(int32_t(m_ybegin + chunk)) : uint32_t(m_line_bytes);
            const unsigned char b = (unsigned char)(want >> (8 * (within % 4)));  // little-endian
            if (data[at - begin] != b)
                return fail("OpenEXR's chunk " + std::to_string(chunk) + " is not where its table says");
        }
    }
    return true;
}

size_t ExrPipeProxy::write(const void* buf, size_t size)
{
    if (m_failed)
        return 0;
    const auto* data = static_cast<const unsigned char*>(buf);
    if (m_table_pos < 0) {
        // Still in the header: held until its end is seen.
        if (m_pos != int64_t(m_head.size())) {
            fail("OpenEXR seeked inside its header");
            return 0;
        }
        m_head.insert(m_head.end(), data, data + size);
        m_pos += int64_t(size);
        const size_t end = header_end(m_head);
        if (end == 0) {
            if (m_head.size() > (size_t(16) << 20)) {
                fail("OpenEXR header over 16 MiB");
                return 0;
            }
            return size;
        }
        // The header, and the table this frame will have.
        m_table_pos = int64_t(end);
        std::vector<unsigned char> head(m_head.begin(), m_head.begin() + long(end));
        head.reserve(end + 8 * size_t(m_nlines));
        for (int64_t i = 0; i < m_nlines; ++i) {
            uint64_t v = chunk_offset(i);
            for (int b = 0; b < 8; ++b)
                head.push_back((unsigned char)(v >> (8 * b)));
        }
        m_table.assign(head.begin() + long(end), head.end());
        if (!write_all(m_fd, head.data(), head.size(), m_error_text)) {
            m_failed = true;
            return 0;
        }
        m_sent = int64_t(head.size());
        // What came after the header's end in this write: table zeros
        // (OpenEXR's placeholder) or more, handled as any later write.
        std::vector<unsigned char> rest(m_head.begin() + long(end), m_head.end());
        m_head.clear();
        m_head.shrink_to_fit();
        const int64_t save = m_pos;
        m_pos = m_table_pos;
        const size_t n = rest.empty() ? 0 : write(rest.data(), rest.size());
        if (n != rest.size())
            return 0;
        m_pos = save;
        return size;
    }
    const int64_t table_end = m_table_pos + 8 * m_nlines;
    if (m_pos >= m_table_pos && m_pos < table_end) {
        // The table: zeros at first, the real offsets at the end.
        if (m_pos + int64_t(size) > table_end) {
            const size_t in_table = size_t(table_end - m_pos);
            if (write(data, in_table) != in_table)
                return 0;
            return in_table + write(data + in_table, size - in_table) == size ? size : 0;
        }
        const size_t at = size_t(m_pos - m_table_pos);
        const bool zeros = std::all_of(data, data + size, [](unsigned char c) { return c == 0; });
        if (!zeros && std::memcmp(m_table.data() + at, data, size) != 0) {
            fail("OpenEXR's offset table is not the one sent");
            return 0;
        }
        if (!zeros)
            m_table_checked += int64_t(size);
        m_pos += int64_t(size);
        return size;
    }
    if (m_pos != m_sent) {
        fail("OpenEXR wrote out of order");
        return 0;
    }
    if (!check_chunk_fields(data, size, m_pos))
        return 0;
    if (!send(data, size))
        return 0;
    m_pos += int64_t(size);
    m_sent = m_pos;
    // The frame's last chunk: nothing waits in the buffer.
    if (m_sent >= int64_t(chunk_offset(m_nlines)) && !flush())
        return 0;
    return size;
}

bool ExrPipeProxy::send(const unsigned char* data, size_t size)
{
    if (m_out.size() + size > kOutBuffer && !flush())
        return false;
    if (size >= kOutBuffer) {  // as large as the buffer: straight out
        if (!write_all(m_fd, data, size, m_error_text))
            return fail(m_error_text);
        return true;
    }
    if (m_out.capacity() < kOutBuffer)
        m_out.reserve(kOutBuffer);
    m_out.insert(m_out.end(), data, data + size);
    return true;
}

bool ExrPipeProxy::flush()
{
    if (m_out.empty())
        return true;
    const bool ok = write_all(m_fd, m_out.data(), m_out.size(), m_error_text);
    m_out.clear();
    return ok || fail(m_error_text);
}

bool ExrPipeProxy::seek(int64_t offset)
{
    if (offset < 0)
        return false;
    m_pos = offset;
    return true;
}

bool ExrPipeProxy::finished(std::string& err) const
{
    if (m_failed) {
        err = m_error_text.empty() ? "write failed" : m_error_text;
        return false;
    }
    if (m_table_pos < 0 || m_sent != int64_t(chunk_offset(m_nlines))
        || m_table_checked != 8 * m_nlines) {
        err = "OpenEXR's file is not the frame its header promised";
        return false;
    }
    return true;
}

}  // namespace hdrfilm
