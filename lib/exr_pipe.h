// Uncompressed scanline OpenEXR written straight into a pipe (exr_pipe.cpp).
#pragma once

#include <OpenImageIO/filesystem.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hdrfilm {

/// An IOProxy for OIIO's OpenEXR writer that sends the file to `fd` as it
/// is written, for a frame of `nlines` scanlines from `ybegin` of
/// `line_bytes` bytes each (width x the bytes of every channel), written
/// uncompressed, scanline, in increasing y.  Holds the header and at most
/// kOutBuffer bytes of the pixels: OpenEXR writes each chunk in three
/// pieces (y, size, line), and a write(2) for each cost the pipe's two ends
/// a system call and a wake-up per piece.
class ExrPipeProxy final : public OIIO::Filesystem::IOProxy {
public:
    ExrPipeProxy(int fd, int64_t ybegin, int64_t nlines, int64_t line_bytes);
    const char* proxytype() const override { return "hdrfilm-exr-pipe"; }
    size_t write(const void* buf, size_t size) override;
    bool seek(int64_t offset) override;
    size_t pwrite(const void*, size_t, int64_t) override { return 0; }
    /// After the writer closed: true if every byte went out and the file
    /// was the one promised; else `err` (a write error such as a broken
    /// pipe, or what differed).
    bool finished(std::string& err) const;
    /// The reason of a failed write, "" if none.
    const std::string& error_text() const { return m_error_text; }

    static constexpr size_t kOutBuffer = size_t(1) << 20;

private:
    uint64_t chunk_offset(int64_t i) const;
    bool send(const unsigned char* data, size_t size);
    bool flush();
    bool check_chunk_fields(const unsigned char* data, size_t size, int64_t pos);
    bool fail(const std::string& why);

    int m_fd;
    int64_t m_ybegin, m_nlines, m_line_bytes;
    std::vector<unsigned char> m_head;   // the header, until its end is seen
    std::vector<unsigned char> m_table;  // the offset table sent
    std::vector<unsigned char> m_out;    // chunks not yet written to fd
    int64_t m_table_pos = -1;            // where the table starts (the header's size)
    int64_t m_sent = 0;                  // bytes written to fd or to m_out
    int64_t m_table_checked = 0;         // bytes of the real table compared
    bool m_failed = false;
    std::string m_error_text;
};

}  // namespace hdrfilm
