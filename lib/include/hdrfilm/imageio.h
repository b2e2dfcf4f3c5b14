// Image I/O for hdrfilm: files and pipes.
//
// Every tool reads one image (a file, or "-" for standard input) into a
// float ImageBuf and writes one (a file, written atomically, or "-" for
// standard output).  Between tools the stream is uncompressed float32
// OpenEXR, which any OpenEXR reader accepts.
#pragma once

#include "hdrfilm/nonfinite.h"

#include <OpenImageIO/imagebuf.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace hdrfilm {

/// The colour-space tag given to images that carry none: the config's
/// scene_linear role (lin_rec709 in hdrfilm's config; ACEScg in the ACES
/// configs).  Tool::input_colorspace() replaces it by the config's name.
inline constexpr const char* kDefaultColorSpace = "scene_linear";

/// The EXR header attribute that carries the colour-space tag between tools
/// (OIIO 2.4's EXR writer does not store `oiio:ColorSpace`).
inline constexpr const char* kColorSpaceAttr = "hdrfilm:ColorSpace";

/// The EXR header attribute (int) that carries a frame's number in streams
/// and sequences (docs/sequences.md).
inline constexpr const char* kFrameAttr = "hdrfilm:Frame";

struct ReadOptions {
    /// Refuse images with more pixels than this, before allocating.
    int64_t max_pixels = int64_t(1) << 30;
    /// The float copies of the frame the work holds at once, the frame
    /// itself included: --max-memory (memory.h) weighs the frame times this.
    double frame_copies = 1;
    /// If given, set to a one-line remark about what was left out (the
    /// other parts of a multi-part file: the first is read).
    std::string* warning = nullptr;
};

/// Whether a frame of `width` x `height` pixels and `nchannels` channels may
/// be read under `opt`: at most --max-pixels pixels, and the frame as float,
/// times opt.frame_copies, within --max-memory (memory.h).  False with the
/// reason in `err`.  Every reader asks before allocating the frame, and a
/// stream's reader as soon as the frame's header is read, before its data.
bool frame_allowed(int64_t width, int64_t height, int nchannels, const ReadOptions& opt,
                   std::string& err);

/// Detect an image format from its first bytes: "openexr", "hdr", "pfm",
/// "tiff", "png", "jpeg", "pnm", "dpx", or "" when unrecognised.
std::string detect_format(const unsigned char* bytes, size_t size);

/// Read `path` ("-" = standard input) into `dst` as float, all channels,
/// first subimage.  The spec keeps the file's metadata; `oiio:ColorSpace`
/// is set (kDefaultColorSpace when untagged).  On failure returns false and
/// sets `err` to a one-line reason (without the file name).
bool read_image(const std::string& path, OIIO::ImageBuf& dst, std::string& err,
                const ReadOptions& opt = {});

/// What can be known of the image file `path` without decoding it: that it
/// is a readable file, not empty, of a recognised format, and (for OpenEXR,
/// TIFF, PNG and DPX) that its header is sound and its data lies within the
/// file (inputcheck.h).  Sets `format` (detect_format's name).  On failure
/// false and `err` a one-line reason, as read_image() gives it.  A sequence
/// checks every frame so before it writes anything.
bool check_image_file(const std::string& path, std::string& format, std::string& err);

/// Read an image from file descriptor `fd` to its end, `prefix` holding bytes
/// already read from it (a tool that peeked at the first bytes).  Held in
/// blocks while decoding, never as one growing buffer.
bool read_image_from_fd(int fd, const std::string& prefix, OIIO::ImageBuf& dst,
                        std::string& err, const ReadOptions& opt = {});

/// Read an image held in memory (the bytes of a whole file).
bool read_image_from_memory(const std::vector<unsigned char>& bytes,
                            OIIO::ImageBuf& dst, std::string& err,
                            const ReadOptions& opt = {});

struct WriteOptions {
    /// "exr", "pfm", "hdr", "tiff", "png", "jpeg", "pnm", "dpx"; empty:
    /// from the file name's extension, or "exr" for standard output.
    std::string format;
    /// Pixel data type in the file; TypeUnknown = float (or uint8 for
    /// formats without float).
    OIIO::TypeDesc dtype = OIIO::TypeUnknown;
    /// Bits per sample for formats that store fewer than their container
    /// (DPX and TIFF at 10 or 12 bits); 0 = the container's.
    int bits = 0;
    /// NAME[:LEVEL] (--compression); empty = default_compression().
    std::string compression;
    /// JPEG quality 1-100 (--quality); 0 = OIIO's default, 98.
    int quality = 0;
};

/// -d TYPE, oiiotool's names: "half", "float", "uint8", "uint16", and
/// "uint10", "uint12" (a 16-bit container holding 10 or 12 bits: DPX and
/// TIFF store that many, hdrdither's --bits 10 and 12).  Sets `type` and
/// `bits` (0 = the container's); false for any other name.
bool parse_data_type(const std::string& name, OIIO::TypeDesc& type, int& bits);
/// The name parse_data_type() takes for `type` and `bits` ("float" for
/// TypeUnknown).
std::string data_type_name(OIIO::TypeDesc type, int bits = 0);
/// "half, float, uint8, uint16, uint10 or uint12".
std::string data_type_list();

/// Whether a file of `format` ("exr", "png", ...) can be written with
/// `opt`'s data type, compression and quality; else false and `err` saying
/// what the format takes ("PNG holds uint8 or uint16, not float").
bool check_write_options(const std::string& format, const WriteOptions& opt, std::string& err);

/// The compression a file of `format` and data type `dtype` is written with
/// when none is asked for (docs/formats.md says why): EXR "none" on
/// standard output (the stream between tools), in files
/// kDefaultExrCompression for float and kDefaultExrHalfCompression for
/// half; PNG "rle" (zlib's Z_RLE strategy); TIFF kDefaultTiffCompression; "" for formats
/// without a choice.
std::string default_compression(const std::string& format, bool to_stream,
                                OIIO::TypeDesc dtype = OIIO::TypeUnknown);

extern const char* const kDefaultExrCompression;
extern const char* const kDefaultExrHalfCompression;
extern const char* const kDefaultTiffCompression;

/// The largest finite half, 65504; larger values round to Inf in half.
inline constexpr float kHalfMax = 65504.0f;

/// What --nonfinite does to finite values of `img` beyond +-65504 before
/// a half-float write: Fix clamps them to +-65504 (the nearest half), Black
/// sets them to 0, Keep and Error leave them (Keep: they are written as
/// +-Inf; Error: the caller refuses the image).  Returns their number.
int64_t fit_half_range(OIIO::ImageBuf& img, Nonfinite policy, int nthreads = 0);

/// The format a path's extension names ("exr", "png", ...), or "".
std::string format_from_extension(const std::string& path);
/// The format an output file `path` is written in, its extension's; ""
/// and `err` listing the extensions known if it names none.
std::string output_format(const std::string& path, std::string& err);

/// Encode `img` in memory as a complete file of `opt.format`.
bool encode_image(const OIIO::ImageBuf& img, const WriteOptions& opt,
                  std::vector<unsigned char>& bytes, std::string& err);

/// Write `img` as a complete file of `opt.format` (default "exr") to the
/// descriptor `fd` (a pipe, standard output): uncompressed scanline EXR,
/// the stream's format, goes out as OpenEXR writes it, without a copy of
/// the frame in memory; other files are encoded in memory, then written.
/// The bytes are those encode_image() makes.
bool write_to_fd(const OIIO::ImageBuf& img, int fd, const WriteOptions& opt, std::string& err);

/// Write `img` to `path` ("-" = standard output).  A file is written to a
/// temporary name in the same folder and renamed into place, so on any
/// failure an existing file is untouched and no partial file is left.
bool write_image(const OIIO::ImageBuf& img, const std::string& path,
                 const WriteOptions& opt, std::string& err);

/// PFM encoder (OIIO 2.4 reads PFM but has no writer): "PF" for three
/// channels, "Pf" for one, little-endian (negative scale), rows stored
/// bottom to top as the format requires.  Images with 4+ channels keep
/// their first three; 2-channel images are refused.
bool encode_pfm(const OIIO::ImageBuf& img, std::vector<unsigned char>& bytes,
                std::string& err);

/// Whether a file can be written at `path`: not a folder, in a folder that
/// exists and can be written (a check before a run writes anything, for a
/// file it writes at the end); else false and `err` the reason.
bool check_output_path(const std::string& path, std::string& err);

/// The atomic writer behind write_image(), for any file: `fill` writes the
/// contents to `fd` (open on a hidden temporary `tmp` beside `path`, which
/// an encoder may also reopen by name); the temporary is renamed over
/// `path` when `fill` succeeds, removed otherwise (and on SIGINT, SIGTERM,
/// SIGHUP in the tools).  False and `err` on failure.
bool write_file_atomic(const std::string& path,
                       const std::function<bool(int fd, const std::string& tmp, std::string& err)>& fill,
                       std::string& err);
/// The same for bytes held in memory (a statistics file).
bool write_file_atomic(const std::string& path, const std::string& bytes, std::string& err);

/// Remove the temporary file write_image() is writing, if any.  Safe to call
/// from a signal handler.
void remove_pending_temporary() noexcept;

/// Registers `path` for remove_pending_temporary() to remove (a file kept
/// for the length of a run); its slot, or -1 if none is free.
int hold_pending(const std::string& path);
/// Forgets a slot of hold_pending()'s.
void release_pending(int slot);

/// The file a write to `path` replaces: `path` with its symbolic links
/// followed, to a file that may not exist yet.  write_image() and
/// write_file_atomic() write there, so that a link stays a link.
std::string output_target(const std::string& path);

/// Write all of `bytes` to file descriptor `fd`, retrying short writes.
bool write_all(int fd, const unsigned char* data, size_t size, std::string& err);

/// When `fd` is a pipe: its buffer raised from Linux's 64 KiB to the most an
/// unprivileged process may set (/proc/sys/fs/pipe-max-size, 1 MiB by
/// default), so that writer and reader take turns 16x less often.  Best
/// effort: where refused, the pipe stays as it was.
void widen_pipe(int fd);

}  // namespace hdrfilm
