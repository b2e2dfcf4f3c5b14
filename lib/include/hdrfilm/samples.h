// The sample stream a renderer writes for hdrfilter (docs/samples.md):
//
//   HDRSAMPLES 1
//   frame 12                  optional: the frame's number (default its index, 1, 2, ...)
//   resolution 640 480
//   channels R G B A          1 to 16 names; A, if present, is alpha
//   colorspace lin_rec709     optional, default lin_rec709
//   format binary             binary (little-endian float32) or text (the default)
//   samples 307200            optional: the number of records that follow
//   end
//
// then records x y c1 ... cN, x and y in raster coordinates of the full image.
// A frame with `samples N` may be followed by another frame: a header and
// its records.  Without `samples`, the records run to the end of the stream.
// Read incrementally: memory is O(1) in the number of samples.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace hdrfilm {

class Film;

inline constexpr const char* kSampleMagic = "HDRSAMPLES";

/// One frame's header.  Nothing carries over from one frame to the next.
struct SampleHeader {
    int width = 0, height = 0;
    std::vector<std::string> channels;
    std::string colorspace = "lin_rec709";
    bool binary = false;
    int64_t samples = -1;  ///< `samples N`: records in the frame; -1: to the end of the stream
    int frame = -1;        ///< `frame N` (N >= 0); -1: none (the reader gives the frame's index)
    int alpha_channel() const;  ///< index of "A", or -1
    int record_floats() const { return 2 + int(channels.size()); }
};

/// Reads a stream frame by frame:
///
///   open(fd, prefix, err);
///   do { ... read() until got == 0 ... } while (next_frame(more, err) && more);
///
/// Errors are one line; they name the line (text, counted from the frame's
/// `HDRSAMPLES` line) and, in a stream of several frames (any frame after
/// the first, or a first one with `samples`), the frame: "frame 2, line 57: ...".
class SampleReader {
public:
    /// Reads the first frame's header from `fd`; `prefix` holds bytes
    /// already read from it.
    bool open(int fd, const std::string& prefix, std::string& err);
    /// The current frame's header; its `frame` is the frame's index when
    /// the header gave none.
    const SampleHeader& header() const { return m_header; }
    /// The current frame's index: 1, 2, ...
    int frame_index() const { return m_index; }
    /// How -v's lines about the current frame begin: "frame 2: " in a
    /// stream of several frames, else "".
    std::string frame_label() const;

    /// Appends up to `max` records (record_floats() floats each; at most
    /// 2^16 at a call) to `out`;
    /// sets `got`: 0 at the end of the current frame (after its `samples`
    /// records, or at the end of the stream).  Returns early with what it
    /// has when no more bytes are waiting (a renderer still rendering), so
    /// that the film stays current.  False and `err` on a malformed
    /// record, or a stream that ends before the frame's `samples` records.
    bool read(std::vector<float>& out, size_t max, size_t& got, std::string& err);
    /// The same into `out`, room for `max` records: a binary frame's
    /// records are read from the input straight into it.
    bool read(float* out, size_t max, size_t& got, std::string& err);

    /// After the current frame (records not read are skipped): reads the
    /// next frame's header.  `more` = false at the end of the stream (or
    /// after a frame without `samples`).  False and `err` when what follows
    /// a frame's records is not a header, or the header is malformed.
    bool next_frame(bool& more, std::string& err);

private:
    bool fill();                  // more bytes into the buffer; false at EOF
    bool waiting() const;         // bytes ready, or coming within a few ms
    bool read_line(std::string& line, std::string& err);
    bool read_header(std::string& err);  // from the frame's first line
    bool read_records(float* out, size_t max, size_t& got, bool& end, std::string& err);
    void skip_blank_lines();      // text: blank and comment lines after a frame
    // How errors begin: "frame 2 (byte 1234), line 57: ", "line 3: ", "".
    std::string where(int64_t line = -1) const;
    int m_fd = -1;
    std::string m_buf;
    size_t m_pos = 0;
    int64_t m_dropped = 0;        // bytes of the stream erased from m_buf's front
    int64_t m_frame_at = 0;       // the current frame's first byte in the stream
    bool m_eof = false;
    int64_t m_line = 0;           // in the current frame
    int m_index = 1;              // the current frame's
    bool m_named = false;         // errors name the frame
    int64_t m_read = 0;           // records of the current frame read
    bool m_ended = false;         // the current frame's records ended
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

/// Adds the records of `r`'s current frame to `film` as they arrive, in
/// batches of up to Film::batch_records() (the film bins each batch), until read() gives
/// none (the end of the frame).  After a batch that brings the records
/// added since the last call to `every` or more (0: never), calls
/// `progress` (hdrfilter's --write-every).  False and read()'s `err`.
bool add_frame(SampleReader& r, Film& film, int nthreads, std::string& err, int64_t every = 0,
               const std::function<void()>& progress = {});

}  // namespace hdrfilm
