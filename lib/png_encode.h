// PNG files deflated on every thread (lib/png_encode.cpp).
#pragma once

#include <string>
#include <vector>

namespace hdrfilm {

/// `png`, a whole PNG file as OIIO's writer made it at zlib level 0 with no
/// filter, rewritten in place with PNG's "sub" filter and deflated at zlib
/// `level` (1-9) with `strategy` ("rle": Z_RLE, "huffman": Z_HUFFMAN_ONLY,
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
