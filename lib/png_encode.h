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

}  // namespace hdrfilm
