// Input checks made before OIIO's decoders (inputcheck.h).
#include "hdrfilm/inputcheck.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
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
    bool have_offsets = false, have_counts = false;
    for (uint64_t i = 0; i < entries; ++i) {
        const unsigned char* e = dir.data() + i * entry_bytes;
        const int tag = int(t.uint(e, 2));
        if (tag == 273 || tag == 324)  // StripOffsets, TileOffsets
            have_offsets = t.values(e, offsets);
        else if (tag == 279 || tag == 325)  // StripByteCounts, TileByteCounts
            have_counts = t.values(e, counts);
    }
    if (!have_offsets || !have_counts || offsets.size() != counts.size())
        return true;  // the decoder's to judge
    for (size_t i = 0; i < offsets.size(); ++i)
        if (offsets[i] > t.size || counts[i] > t.size - offsets[i]) {
            err = "truncated TIFF file (block " + std::to_string(i + 1) + " of "
                  + std::to_string(offsets.size()) + " ends past the end of the file)";
            return false;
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
