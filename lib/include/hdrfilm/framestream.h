// Frames of a multi-frame stream, read one at a time.
//
// A stream on standard input is any concatenation of complete files, each
// one frame:
//
// - single-part OpenEXR files, flat (not deep), scanline or tiled (one
//   level, MIP-mapped or RIP-mapped), with any compression OpenEXR 3.1
//   writes (none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab);
// - PFM files: "PF" (3 channels) or "Pf" (1 channel), whitespace, width,
//   height and scale as text (a '#' starts a comment to the end of the
//   line, as OIIO's reader allows), one whitespace byte, then
//   width * height * channels float32 values.
//
// Any other format (Radiance HDR, TIFF, PNG, JPEG, PNM, DPX) cannot be
// framed by its header, so it is only accepted as the first frame and then
// is the whole rest of the input.  After an OpenEXR or PFM frame, anything
// that is not another OpenEXR or PFM file is an error.
//
// How a frame's end is found:
// - OpenEXR: the header (attributes until a null byte), then the offset
//   table (one uint64 per chunk), then the chunks.  The number of chunks is
//   the `chunkCount` attribute when present; otherwise, for scanline files,
//   ceil(data window height / lines per chunk), the lines per chunk being
//   given by the compression (1 for none/rle/zips, 16 for zip/pxr24, 32 for
//   piz/b44/b44a/dwaa, 256 for dwab); for tiled files, the tiles of every
//   level the `tiles` attribute describes (its level and rounding modes).
//   Each chunk starts with a small header (scanline: y and data size;
//   tiled: tile x, y, level x, y and data size).  The frame ends at the
//   furthest chunk end (offset + chunk header + data size), and every byte
//   up to there, gaps included, belongs to the frame.
// - PFM: header length + width * height * channels * 4 bytes.
//
// Reading is sequential from a file descriptor that may be a pipe: no
// seeking, short reads and EINTR are handled, and exactly one frame's bytes
// are read from the descriptor at a time (never a byte of the next frame,
// so after next() returns the descriptor is positioned just after the
// frame).  A non-blocking descriptor is waited on with poll(2).
//
// Memory: only the frame being read is held, in FrameBytes::bytes, and it
// grows only as bytes arrive: geometrically (copies stay linear), to at
// most twice the bytes received, and for OpenEXR and PFM frames, past
// their header, never beyond the size the bytes so far prove the frame to
// have.  So a lying size field costs an error, not a huge allocation.  A
// buffer that had to grow ends with a capacity of exactly the frame's size
// (OpenEXR, PFM) or at most twice it (other formats, read to the end); one
// reused from a larger frame keeps its capacity.
//
// Validation (the parser is meant to survive any input): an OpenEXR header
// over 16 MiB, unknown version flags, deep or multi-part files, missing or
// malformed required attributes (channels, compression, dataWindow, tiles),
// a data window with more pixels than `max_pixels`, offsets before the end
// of the table or past the largest size the header allows, overlapping
// chunks, and chunk sizes that are not positive or exceed what the chunk's
// pixels could need (uncompressed, with margin) are errors.
//
// Errors are one line naming the frame's 1-based index and the byte offset
// of its first byte in the stream, e.g.
//   "frame 2 (byte 12345): truncated OpenEXR file (ends in chunk 17 of 64)"
//   "frame 3 (byte 999): not an OpenEXR or PFM frame (garbage between frames?)"
#pragma once

#include "hdrfilm/imageio.h"

#include <cstdint>
#include <string>
#include <vector>

namespace hdrfilm {

struct FrameBytes {
    std::vector<unsigned char> bytes;  ///< one complete file
    int index = 0;                     ///< 1-based position in the stream
    int64_t offset = 0;                ///< byte offset of its first byte in the stream
    std::string format;                ///< as detect_format(): "openexr", "pfm", ...
};

class FrameReader {
public:
    /// Reads frames from `fd`, which is positioned after `prefix`: bytes
    /// already read from it (a caller that peeked).  `opt.max_pixels` bounds
    /// the data window of each OpenEXR frame and the size of each PFM frame.
    /// The descriptor is not closed.
    explicit FrameReader(int fd, std::string prefix = {}, const ReadOptions& opt = {});

    /// The next frame: 1 = a frame in `f` (its bytes replace those `f` held,
    /// reusing their capacity), 0 = clean end of stream (no byte left at a
    /// frame boundary; trailing whitespace is not clean), -1 = error with
    /// `err` set to a one-line reason naming the frame's index and byte
    /// offset.  After 0 or -1, later calls return the same again.
    int next(FrameBytes& f, std::string& err);

    /// Bytes of the stream consumed so far (prefix included): the offset of
    /// the next frame after next() returned 1.
    int64_t position() const { return m_pos; }

    /// Frames returned so far.
    int frames_read() const { return m_index; }

    /// The longest OpenEXR header accepted.
    static constexpr size_t kMaxExrHeader = size_t(16) << 20;

private:
    friend struct FrameParse;
    // Reads up to `size` bytes (the prefix first): > 0 bytes read, 0 at end
    // of input, -1 on a read error (errno kept).
    long raw_read(unsigned char* dst, size_t size);

    int m_fd;
    std::string m_prefix;
    size_t m_prefix_used = 0;
    ReadOptions m_opt;
    int m_index = 0;
    int64_t m_pos = 0;
    int m_state = 1;  // 1 = reading, 0 = ended, -1 = failed
    bool m_whole_input = false;  // the one frame was the rest of the input
    std::string m_error;
    std::vector<unsigned char> m_scratch;
};

}  // namespace hdrfilm
