// The sample stream (see samples.h and docs/samples.md).
#include "hdrfilm/samples.h"
#include "hdrfilm/film.h"

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/strutil.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

namespace hdrfilm {

using OIIO::Strutil::fmt::format;

int SampleHeader::alpha_channel() const
{
    for (size_t i = 0; i < channels.size(); ++i)
        if (channels[i] == "A")
            return int(i);
    return -1;
}

std::string sample_header(const SampleHeader& h)
{
    std::string s = format("{} 1\nresolution {} {}\nchannels", kSampleMagic, h.width, h.height);
    for (const auto& c : h.channels)
        s += " " + c;
    s += format("\ncolorspace {}\nformat {}\nend\n", h.colorspace, h.binary ? "binary" : "text");
    return s;
}

bool SampleReader::fill()
{
    if (m_eof)
        return false;
    if (m_pos > 0 && m_pos >= m_buf.size() / 2) {  // drop what was consumed
        m_buf.erase(0, m_pos);
        m_pos = 0;
    }
    char chunk[1 << 16];
    for (;;) {
        ssize_t n = ::read(m_fd, chunk, sizeof chunk);
        if (n > 0) {
            m_buf.append(chunk, size_t(n));
            return true;
        }
        if (n == 0 || errno != EINTR) {
            m_eof = true;
            return false;
        }
    }
}

bool SampleReader::waiting() const
{
    pollfd p = {m_fd, POLLIN, 0};
    return ::poll(&p, 1, 0) > 0;  // regular files are always ready
}

bool SampleReader::read_line(std::string& line, std::string& err)
{
    for (;;) {
        size_t nl = m_buf.find('\n', m_pos);
        if (nl != std::string::npos) {
            line.assign(m_buf, m_pos, nl - m_pos);
            if (!line.empty() && line.back() == '\r')
                line.pop_back();
            m_pos = nl + 1;
            ++m_line;
            return true;
        }
        if (m_buf.size() - m_pos > 65536) {
            err = format("line {}: longer than 64 KiB", m_line + 1);
            return false;
        }
        if (!fill()) {
            if (m_pos < m_buf.size()) {  // a last line without newline
                line.assign(m_buf, m_pos, std::string::npos);
                m_pos = m_buf.size();
                ++m_line;
                return true;
            }
            return false;
        }
    }
}

bool SampleReader::open(int fd, const std::string& prefix, std::string& err)
{
    m_fd = fd;
    m_buf = prefix;
    m_pos = 0;
    std::string line;
    bool have_res = false, have_ch = false, ended = false;
    size_t header_bytes = 0;
    while (read_line(line, err)) {
        header_bytes += line.size() + 1;
        if (header_bytes > 65536) {
            err = "header longer than 64 KiB (no 'end' line?)";
            return false;
        }
        auto words = OIIO::Strutil::splits(line);
        if (m_line == 1) {
            if (words.size() != 2 || words[0] != kSampleMagic) {
                err = "not a sample stream (the first line must be 'HDRSAMPLES 1')";
                return false;
            }
            if (words[1] != "1") {
                err = "sample stream version " + words[1] + " is not supported (this reads 1)";
                return false;
            }
            continue;
        }
        if (words.empty() || words[0][0] == '#')
            continue;
        const std::string& key = words[0];
        if (key == "end") {
            ended = true;
            break;
        } else if (key == "resolution") {
            char* e1 = nullptr;
            char* e2 = nullptr;
            long w = words.size() == 3 ? std::strtol(words[1].c_str(), &e1, 10) : 0;
            long h = words.size() == 3 ? std::strtol(words[2].c_str(), &e2, 10) : 0;
            if (words.size() != 3 || *e1 || *e2 || w < 1 || h < 1 || w > (1 << 30) || h > (1 << 30)) {
                err = format("line {}: 'resolution' needs two positive whole numbers", m_line);
                return false;
            }
            m_header.width = int(w), m_header.height = int(h);
            have_res = true;
        } else if (key == "channels") {
            if (words.size() < 2 || words.size() > 17) {
                err = format("line {}: 'channels' needs 1 to 16 names", m_line);
                return false;
            }
            m_header.channels.assign(words.begin() + 1, words.end());
            have_ch = true;
        } else if (key == "colorspace") {
            if (words.size() != 2) {
                err = format("line {}: 'colorspace' needs one name", m_line);
                return false;
            }
            m_header.colorspace = words[1];
        } else if (key == "format") {
            if (words.size() != 2 || (words[1] != "binary" && words[1] != "text")) {
                err = format("line {}: 'format' is 'binary' or 'text'", m_line);
                return false;
            }
            m_header.binary = words[1] == "binary";
        } else {
            err = format("line {}: unknown header key '{}'", m_line, key);
            return false;
        }
    }
    if (!err.empty())
        return false;
    if (m_line == 0) {
        err = "empty sample stream";
        return false;
    }
    if (!ended) {
        err = "the header has no 'end' line";
        return false;
    }
    if (!have_res || !have_ch) {
        err = std::string("the header lacks '") + (have_res ? "channels" : "resolution") + "'";
        return false;
    }
    return true;
}

bool SampleReader::read(std::vector<float>& out, size_t max, size_t& got, std::string& err)
{
    got = 0;
    const int nf = m_header.record_floats();
    if (m_header.binary) {
        const size_t rec = size_t(nf) * 4;
        while (got < max) {
            if (m_buf.size() - m_pos < rec && got > 0 && !waiting())
                return true;  // the rest is still being rendered
            if (m_buf.size() - m_pos < rec && !fill()) {
                if (m_buf.size() > m_pos) {
                    err = format("truncated last record ({} of {} bytes)", m_buf.size() - m_pos, rec);
                    return false;
                }
                return true;
            }
            while (got < max && m_buf.size() - m_pos >= rec) {
                const size_t at = out.size();
                out.resize(at + nf);
                std::memcpy(&out[at], m_buf.data() + m_pos, rec);
                if (!OIIO::littleendian())
                    OIIO::swap_endian(&out[at], nf);
                m_pos += rec;
                ++got;
            }
        }
        return true;
    }
    std::string line;
    while (got < max) {
        if (got > 0 && m_buf.find('\n', m_pos) == std::string::npos && !waiting())
            return true;  // the rest is still being rendered
        if (!read_line(line, err))
            return err.empty();
        const char* p = line.c_str();
        while (*p == ' ' || *p == '\t')
            ++p;
        if (!*p || *p == '#')
            continue;
        const size_t at = out.size();
        out.resize(at + nf);
        for (int i = 0; i < nf; ++i) {
            while (*p == ' ' || *p == '\t')
                ++p;
            char* end = nullptr;
            out[at + i] = std::strtof(p, &end);
            if (end == p) {
                err = *p ? format("line {}: '{}' is not a number", m_line,
                                  std::string(p, std::strcspn(p, " \t")))
                         : format("line {}: {} numbers, a record has {}", m_line, i, nf);
                return false;
            }
            p = end;
        }
        while (*p == ' ' || *p == '\t')
            ++p;
        if (*p && *p != '#') {
            err = format("line {}: more than the {} numbers of a record", m_line, nf);
            return false;
        }
        ++got;
    }
    return true;
}

void SniffedInput::close()
{
    if (fd > 0)
        ::close(fd);
    fd = -1;
}

bool sniff_input(const std::string& path, SniffedInput& in, std::string& err)
{
    in.close();
    in.head.clear();
    in.samples = false;
    if (path != "-") {
        int fd = ::open(path.c_str(), O_RDONLY);
        if (fd < 0) {
            err = errno == ENOENT ? "no such file" : std::strerror(errno);
            return false;
        }
        in.fd = fd;
    } else if (isatty(0)) {
        err = "no input: standard input is a terminal (give a file name, or pipe samples or an image in)";
        return false;
    } else {
        in.fd = 0;
    }
    const size_t n = std::strlen(kSampleMagic);
    char buf[16];
    while (in.head.size() < n) {
        ssize_t got = ::read(in.fd, buf, n - in.head.size());
        if (got < 0 && errno == EINTR)
            continue;
        if (got <= 0)
            break;
        in.head.append(buf, size_t(got));
    }
    if (in.head.empty()) {
        err = path == "-" ? "empty input (nothing on standard input)" : "empty file";
        in.close();
        return false;
    }
    in.samples = in.head == kSampleMagic;
    return true;
}

bool add_frame(SampleReader& r, Film& film, int nthreads, std::string& err, int64_t every,
               const std::function<void()>& progress)
{
    const size_t kBatch = 1 << 20;  // binning wants many samples per batch
    std::vector<float> batch;
    int64_t since = 0;
    for (;;) {
        batch.clear();
        size_t got = 0;
        if (!r.read(batch, kBatch, got, err))
            return false;
        if (got == 0)
            return true;
        film.add_samples(batch.data(), got, nthreads);
        since += int64_t(got);
        if (every > 0 && since >= every && progress) {
            progress();
            since = 0;
        }
    }
}

}  // namespace hdrfilm
