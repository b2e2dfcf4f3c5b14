// PNG files deflated on every thread (lib/png_encode.cpp).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace hdrfilm {

/// Long runs, as "auto" counts them: chains of at least kLongRunWords
/// aligned 8-byte words whose bytes all have one value (runs of 32 bytes
/// or more); and the share of a piece's bytes in them from which "auto"
/// deflates it with Z_RLE (png_encode.cpp says how both were chosen).
inline constexpr size_t kLongRunWords = 4;
inline constexpr double kRunShare = 0.10;

/// The share of the bytes [p, p + n) that lie in long runs (0 if n = 0).
double png_long_run_share(const unsigned char* p, size_t n);

/// The rows of a piece the encoder deflates on its own: whole rows of
/// `stride` bytes (a filter byte and the row's), about 1 MiB.
size_t png_piece_rows(size_t stride);

/// `height` rows of `width` pixels of `nch` native samples (8 or 16-bit in
/// the machine's byte order) as PNG deflates them: each row its filter
/// byte and its bytes (16-bit big-endian), "sub"-filtered.
std::vector<unsigned char> png_filtered_rows(const unsigned char* rows, size_t width, size_t height, int nch,
                                             int bitdepth);

/// The zlib strategy "auto" gives the filtered bytes [p, p + n): Z_RLE
/// where at least kRunShare of them lie in long runs, else Z_HUFFMAN_ONLY.
int png_piece_strategy(const unsigned char* p, size_t n);

/// `png`, a whole PNG file as OIIO's writer made it at zlib level 0 with no
/// filter, rewritten in place with PNG's "sub" filter and deflated at zlib
/// `level` (1-9) with `strategy` ("rle": Z_RLE, "huffman": Z_HUFFMAN_ONLY,
/// "auto": one of the two for each piece of rows, png_piece_strategy();
/// else zlib's default) on every thread of OIIO's pool.  Every chunk but the
/// image data is kept byte for byte; the pixels decode the same.  False
/// with `err` if `png` is not such a file.
bool png_recompress(std::vector<unsigned char>& png, int level, const std::string& strategy,
                    std::string& err);

/// `png`, a one-row PNG file as OIIO's writer made it from the first row of
/// `rows`, made the file of all `height` rows (native samples, 8 or 16-bit
/// in the machine's byte order, no alpha to de-associate): IHDR's height
/// set, and the image data deflated as png_recompress() does.  Every other
/// chunk is kept byte for byte.
bool png_from_rows(std::vector<unsigned char>& png, const unsigned char* rows, int height, int level,
                   const std::string& strategy, std::string& err);

}  // namespace hdrfilm
