// The sample stream a renderer writes for hdrfilter (docs/samples.md):
//
//   HDRSAMPLES 1
//   resolution 640 480
//   channels R G B A          1 to 16 names; A, if present, is alpha
//   colorspace lin_rec709     optional, default lin_rec709
//   format binary             binary (little-endian float32) or text (the default)
//   end
//
// then records x y c1 ... cN, x and y in raster coordinates of the full image.
// Read incrementally: memory is O(1) in the number of samples.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace hdrfilm {

class Film;

inline constexpr const char* kSampleMagic = "HDRSAMPLES";

struct SampleHeader {
    int width = 0, height = 0;
    std::vector<std::string> channels;
    std::string colorspace = "lin_rec709";
    bool binary = false;
    int alpha_channel() const;  ///< index of "A", or -1
    int record_floats() const { return 2 + int(channels.size()); }
};

class SampleReader {
public:
    /// Reads the header from `fd`; `prefix` holds bytes already read from it.
    bool open(int fd, const std::string& prefix, std::string& err);
    const SampleHeader& header() const { return m_header; }

    /// Appends up to `max` records (record_floats() floats each) to `out`;
    /// sets `got` (0 at the end of the stream).  Returns early with what it
    /// has when no more bytes are waiting (a renderer still rendering), so
    /// that the film stays current.  False and `err` on a
    /// malformed record (with its line number for text).
    bool read(std::vector<float>& out, size_t max, size_t& got, std::string& err);

private:
    bool fill();                  // more bytes into the buffer; false at EOF
    bool waiting() const;         // bytes can be read without blocking
    bool read_line(std::string& line, std::string& err);
    int m_fd = -1;
    std::string m_buf;
    size_t m_pos = 0;
    bool m_eof = false;
    int64_t m_line = 0;
    SampleHeader m_header;
};

/// Writes a header (for renderers written in C++, and for tests).
std::string sample_header(const SampleHeader& h);

/// An input opened and told apart: a sample stream or an image.
struct SniffedInput {
    int fd = -1;           ///< the open input: a file, or 0 (standard input)
    std::string head;      ///< its first bytes, already read: give them to
                           ///< SampleReader::open or read_image_from_fd
    bool samples = false;  ///< a sample stream (it starts with kSampleMagic)
    SniffedInput() = default;
    SniffedInput(const SniffedInput&) = delete;
    SniffedInput& operator=(const SniffedInput&) = delete;
    ~SniffedInput() { close(); }
    void close();  ///< closes a file (never standard input); fd = -1
};

/// Opens `path` ("-" = standard input, refused when it is a terminal),
/// reads its first bytes and tells a sample stream from an image.  False
/// and a one-line `err` on failure: "no such file", "empty file", "empty
/// input (nothing on standard input)", ...
bool sniff_input(const std::string& path, SniffedInput& in, std::string& err);

/// Adds the records `r` reads to `film` as they arrive, in batches of up
/// to 2^20 (the film bins each batch), until read() gives none.  After a
/// batch that brings the records added since the last call to `every` or
/// more (0: never), calls `progress` (hdrfilter's --write-every).  False
/// and read()'s `err` on a malformed record.
bool add_frame(SampleReader& r, Film& film, int nthreads, std::string& err, int64_t every = 0,
               const std::function<void()>& progress = {});

}  // namespace hdrfilm
