// The sample stream (see samples.h and docs/samples.md).
#include "hdrfilm/samples.h"
#include "hdrfilm/film.h"
#include "hdrfilm/imageio.h"

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <memory>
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
    std::string s = format("{} 1\n", kSampleMagic);
    if (h.frame >= 0)
        s += format("frame {}\n", h.frame);
    s += format("resolution {} {}\nchannels", h.width, h.height);
    for (const auto& c : h.channels)
        s += " " + c;
    s += format("\ncolorspace {}\nformat {}\n", h.colorspace, h.binary ? "binary" : "text");
    if (h.samples >= 0)
        s += format("samples {}\n", h.samples);
    return s + "end\n";
}

// "1 record", "20 records".
static std::string count(int64_t n, const char* what)
{
    return format("{} {}{}", n, what, n == 1 ? "" : "s");
}

std::string SampleReader::frame_label() const
{
    return m_named ? format("frame {}: ", m_index) : "";
}

std::string SampleReader::where(int64_t line) const
{
    std::string s = m_named ? format("frame {} (byte {})", m_index, m_frame_at) : "";
    if (line >= 0)
        s += (s.empty() ? "" : ", ") + format("line {}", line);
    return s.empty() ? s : s + ": ";
}

bool SampleReader::fill()
{
    if (m_eof)
        return false;
    if (m_pos > 0 && m_pos >= m_buf.size() / 2) {  // drop what was consumed
        m_buf.erase(0, m_pos);
        m_dropped += int64_t(m_pos);
        m_pos = 0;
    }
    // Read straight into the buffer's end, up to 1 MiB at a time (a
    // renderer's pipe gives what it has; a file, a binary stream's records
    // in few system calls).
    const size_t at = m_buf.size(), want = size_t(1) << 20;
    m_buf.resize(at + want);
    for (;;) {
        ssize_t n = ::read(m_fd, &m_buf[at], want);
        if (n > 0) {
            m_buf.resize(at + size_t(n));
            return true;
        }
        if (n == 0 || errno != EINTR) {
            m_buf.resize(at);
            m_eof = true;
            return false;
        }
    }
}

bool SampleReader::waiting() const
{
    // Bytes ready, or coming within kWaitMs.  A pipe holds 64 KiB, so a
    // reader that drains it faster than the writer fills it finds it empty
    // between writes: asked without waiting (poll's timeout 0), it returned
    // a batch of a few thousand records every 64 KiB, and binning so few
    // does not pay (random order from `cat file |`: 6-7 M samples/s
    // against 30 from the file itself, the batch's full 2^18-2^20 records).
    // A writer that pauses for longer is a renderer still rendering: what
    // has come is added then, so the film (and --write-every) stays current.
    constexpr int kWaitMs = 20;
    pollfd p = {m_fd, POLLIN, 0};
    return ::poll(&p, 1, kWaitMs) > 0;  // regular files are always ready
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
            err = where(m_line + 1) + "longer than 64 KiB";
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
    widen_pipe(fd);  // a renderer's pipe: turns every 1 MiB, not 64 KiB
    m_buf = prefix;
    m_pos = 0;
    m_dropped = 0;
    m_eof = false;
    m_index = 1;
    return read_header(err);
}

// The frame's header, from its first line ("HDRSAMPLES 1") to "end".
bool SampleReader::read_header(std::string& err)
{
    m_header = SampleHeader();
    m_frame_at = m_dropped + int64_t(m_pos);
    m_line = 0;
    m_read = 0;
    m_ended = false;
    m_named = m_index > 1;
    std::string line;
    bool have_res = false, have_ch = false, ended = false;
    size_t header_bytes = 0;
    auto whole = [](const std::string& w, int64_t hi, int64_t& v) {
        char* e = nullptr;
        errno = 0;
        long long x = std::strtoll(w.c_str(), &e, 10);
        v = x;
        return !w.empty() && !*e && errno == 0 && x >= 0 && x <= hi;
    };
    while (read_line(line, err)) {
        header_bytes += line.size() + 1;
        if (header_bytes > 65536) {
            err = where() + "header longer than 64 KiB (no 'end' line?)";
            return false;
        }
        auto words = OIIO::Strutil::splits(line);
        if (m_line == 1) {
            if (words.size() != 2 || words[0] != kSampleMagic) {
                err = m_index == 1 ? "not a sample stream (the first line must be 'HDRSAMPLES 1')"
                                   : where(1) + "not a frame's header (its first line must be 'HDRSAMPLES 1')";
                return false;
            }
            if (words[1] != "1") {
                err = where() + "sample stream version " + words[1] + " is not supported (this reads 1)";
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
                err = where(m_line) + "'resolution' needs two positive whole numbers";
                return false;
            }
            m_header.width = int(w), m_header.height = int(h);
            have_res = true;
        } else if (key == "channels") {
            if (words.size() < 2 || words.size() > 17) {
                err = where(m_line) + "'channels' needs 1 to 16 names";
                return false;
            }
            m_header.channels.assign(words.begin() + 1, words.end());
            for (size_t i = 0; i < m_header.channels.size(); ++i)
                for (size_t j = 0; j < i; ++j)
                    if (m_header.channels[i] == m_header.channels[j]) {
                        err = where(m_line) + format("'channels' names '{}' twice", m_header.channels[i]);
                        return false;
                    }
            have_ch = true;
        } else if (key == "colorspace") {
            if (words.size() != 2) {
                err = where(m_line) + "'colorspace' needs one name";
                return false;
            }
            m_header.colorspace = words[1];
        } else if (key == "format") {
            if (words.size() != 2 || (words[1] != "binary" && words[1] != "text")) {
                err = where(m_line) + "'format' is 'binary' or 'text'";
                return false;
            }
            m_header.binary = words[1] == "binary";
        } else if (key == "samples") {
            int64_t n = 0;
            if (words.size() != 2 || !whole(words[1], INT64_MAX, n)) {
                err = where(m_line) + "'samples' needs the number of records, a whole number";
                return false;
            }
            m_header.samples = n;
        } else if (key == "frame") {
            int64_t n = 0;
            if (words.size() != 2 || !whole(words[1], INT32_MAX, n)) {
                err = where(m_line) + "'frame' needs the frame's number, a whole number";
                return false;
            }
            m_header.frame = int(n);
        } else {
            err = where(m_line) + format("unknown header key '{}'", key);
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
        err = where() + "the header has no 'end' line";
        return false;
    }
    if (!have_res || !have_ch) {
        err = where() + "the header lacks '" + (have_res ? "channels" : "resolution") + "'";
        return false;
    }
    if (m_header.frame < 0)
        m_header.frame = m_index;
    m_named = m_index > 1 || m_header.samples >= 0;
    return true;
}

bool SampleReader::read(std::vector<float>& out, size_t max, size_t& got, std::string& err)
{
    got = 0;
    const int64_t n = m_header.samples;
    if (m_ended)
        return true;
    if (n >= 0 && uint64_t(n - m_read) < max)
        max = size_t(n - m_read);
    max = std::min(max, size_t(1) << 16);  // room made for them: up to 2^16 at a call
    const size_t at = out.size(), nf = size_t(m_header.record_floats());
    out.resize(at + max * nf);
    const bool ok = read(out.data() + at, max, got, err);
    out.resize(at + got * nf);
    return ok;
}

bool SampleReader::read(float* out, size_t max, size_t& got, std::string& err)
{
    got = 0;
    const int64_t n = m_header.samples;
    if (m_ended || max == 0)
        return true;
    if (n >= 0 && uint64_t(n - m_read) < max)
        max = size_t(n - m_read);
    bool end = false;  // the stream's end
    if (max > 0 && !read_records(out, max, got, end, err))
        return false;
    m_read += int64_t(got);
    if (end && n >= 0 && m_read < n) {
        err = where() + format("the stream ends after {} of {}", m_read, count(n, "record"));
        return false;
    }
    m_ended = end || m_read == n;
    return true;
}

bool SampleReader::read_records(float* out, size_t max, size_t& got, bool& end, std::string& err)
{
    const int nf = m_header.record_floats();
    if (m_header.binary) {
        const size_t rec = size_t(nf) * 4;
        while (got < max) {
            const size_t have = m_buf.size() - m_pos;
            if (have >= rec) {  // the whole records the buffer holds, at once
                const size_t k = std::min(max - got, have / rec);
                std::memcpy(out + got * nf, m_buf.data() + m_pos, k * rec);
                if (!OIIO::littleendian())
                    OIIO::swap_endian(out + got * nf, int(k * nf));
                m_pos += k * rec;
                got += k;
                continue;
            }
            if (got > 0 && !waiting())
                return true;  // the rest is still being rendered
            if (have == 0 && !m_eof) {
                // Nothing buffered: read straight into `out` (no copy
                // through the buffer); a last partial record's bytes go
                // to the buffer, to be completed by the next read.
                m_dropped += int64_t(m_buf.size());  // (all consumed: have == 0)
                m_buf.clear();
                m_pos = 0;
                char* dst = reinterpret_cast<char*>(out + got * nf);
                ssize_t r = ::read(m_fd, dst, (max - got) * rec);
                if (r < 0 && errno == EINTR)
                    continue;
                if (r <= 0) {
                    m_eof = true;
                    continue;
                }
                const size_t k = size_t(r) / rec;
                if (!OIIO::littleendian())
                    OIIO::swap_endian(out + got * nf, int(k * nf));
                m_buf.assign(dst + k * rec, size_t(r) - k * rec);
                m_dropped += int64_t(k * rec);  // read past the buffer
                got += k;
                continue;
            }
            if (!fill()) {
                if (m_buf.size() > m_pos) {
                    err = where() + format("truncated last record ({} of {} bytes)", m_buf.size() - m_pos, rec);
                    return false;
                }
                end = true;
                return true;
            }
        }
        return true;
    }
    std::string line;
    while (got < max) {
        if (got > 0 && m_buf.find('\n', m_pos) == std::string::npos && !waiting())
            return true;  // the rest is still being rendered
        if (!read_line(line, err)) {
            end = err.empty();
            return end;
        }
        const char* p = line.c_str();
        while (*p == ' ' || *p == '\t')
            ++p;
        if (!*p || *p == '#')
            continue;
        if (!std::strncmp(p, kSampleMagic, std::strlen(kSampleMagic))) {
            const int64_t n = m_header.samples, k = m_read + int64_t(got);
            err = where(m_line) + (n >= 0 ? format("a new header after {} of {}", k, count(n, "record"))
                                          : std::string("a new header, but this frame's has no 'samples N' "
                                                        "(its records run to the end of the stream)"));
            return false;
        }
        float* const r = out + got * nf;
        for (int i = 0; i < nf; ++i) {
            while (*p == ' ' || *p == '\t')
                ++p;
            char* e = nullptr;
            r[i] = std::strtof(p, &e);
            // A number ends where its word does: "1e" or "1,5" is one word
            // that is not a number (strtof alone would take the "1" of it).
            const bool ends = *e == 0 || *e == ' ' || *e == '\t' || *e == '\r' || *e == '#';
            if (e == p || !ends) {
                err = where(m_line) + (*p ? format("'{}' is not a number", std::string(p, std::strcspn(p, " \t\r#")))
                                          : format("{} numbers, a record has {}", i, nf));
                return false;
            }
            p = e;
        }
        while (*p == ' ' || *p == '\t')
            ++p;
        if (*p && *p != '#') {
            err = where(m_line) + format("more than the {} numbers of a record", nf);
            return false;
        }
        ++got;
    }
    return true;
}

void SampleReader::skip_blank_lines()
{
    for (;;) {
        size_t nl = m_buf.find('\n', m_pos);
        if (nl == std::string::npos) {
            if (m_buf.size() - m_pos <= 65536 && fill())
                continue;
            nl = m_buf.size();  // a last line without newline, or a long one
        }
        size_t i = m_pos;
        while (i < nl && (m_buf[i] == ' ' || m_buf[i] == '\t' || m_buf[i] == '\r'))
            ++i;
        if ((i < nl && m_buf[i] != '#') || m_pos == m_buf.size())
            return;  // content, or nothing left
        m_pos = std::min(nl + 1, m_buf.size());
        ++m_line;
    }
}

bool SampleReader::next_frame(bool& more, std::string& err)
{
    more = false;
    std::vector<float> rest;  // the records not read, skipped
    for (size_t got = 1; got > 0;) {
        rest.clear();
        if (!read(rest, 1 << 16, got, err))
            return false;
    }
    if (m_header.samples < 0)
        return true;  // its records ran to the end of the stream
    if (!m_header.binary)
        skip_blank_lines();
    const size_t n = std::strlen(kSampleMagic);
    while (m_buf.size() - m_pos < n && fill()) {
    }
    if (m_buf.size() == m_pos)
        return true;  // the end of the stream
    if (m_buf.compare(m_pos, n, kSampleMagic) != 0) {
        // Count what follows (up to 1 MiB): too many records, or garbage.
        const int64_t line = m_header.binary ? -1 : m_line + 1;
        size_t extra = 0;
        do {
            extra += m_buf.size() - m_pos;
            m_pos = m_buf.size();
        } while (extra < (1 << 20) && fill());
        err = where(line) + format("{}{} after its {} {} not a new header", extra < (1 << 20) ? "" : "at least ",
                                   count(int64_t(extra), "byte"), count(m_header.samples, "record"),
                                   extra == 1 ? "is" : "are");
        return false;
    }
    ++m_index;
    if (!read_header(err))
        return false;
    more = true;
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
        if (got < 0 && in.head.empty()) {  // a folder (EISDIR), or a read error
            err = errno == EISDIR && path != "-" ? std::string("is a folder, not an image")
                                                 : std::string("cannot read: ") + std::strerror(errno);
            in.close();
            return false;
        }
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
    // The film's batch (Film::batch_records: binning wants many samples a
    // batch; memory wants few), read into once per frame's buffer, never
    // zeroed (every record used is read).
    const size_t max = film.batch_records();
    std::unique_ptr<float[]> batch(new float[max * size_t(r.header().record_floats())]);
    int64_t since = 0;
    for (;;) {
        size_t got = 0;
        if (!r.read(batch.get(), max, got, err))
            return false;
        if (got == 0)
            return true;
        film.add_samples(batch.get(), got, nthreads);
        since += int64_t(got);
        if (every > 0 && since >= every && progress) {
            progress();
            since = 0;
        }
    }
}

}  // namespace hdrfilm
