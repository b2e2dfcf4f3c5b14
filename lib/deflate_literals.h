// Deflate by Huffman coding alone, for the noisy pieces of a PNG's rows
// (png_encode.cpp).
//
// Why not zlib's Z_HUFFMAN_ONLY: zlib 1.2.13 (Debian 12's) codes a dithered
// 8-bit frame's filtered rows at about 80 MB/s of one core (its deflate_huff
// tallies each byte as a symbol of its LZ77 machinery, then codes the tally),
// some 75 ms a 2048x1024 RGB frame, the largest single cost of a shot's last
// tool; libdeflate has no Huffman-only mode, and its fastest level is no
// faster on such bytes (79 MB/s) and 4 % larger.  Counting the bytes and
// writing each one's code is all the format needs (RFC 1951, 3.2.7).
#pragma once

#include <cstddef>
#include <vector>

namespace hdrfilm {

/// Appends to `out` the raw deflate (RFC 1951) of `data` (`n` bytes) as
/// literals only, in blocks of dynamic Huffman codes (kLiteralBlock bytes
/// each, the last one shorter).  If `last`, the last block is the stream's
/// final one and the stream is padded to a byte; else the data ends with an
/// empty stored block on a byte boundary, as zlib's Z_SYNC_FLUSH ends it, so
/// that pieces coded one by one join into one stream.
void deflate_literals(const unsigned char* data, size_t n, bool last, std::vector<unsigned char>& out);

/// Input bytes a block (a block's codes fit its own bytes' statistics).
inline constexpr size_t kLiteralBlock = size_t(64) << 10;

/// Huffman code lengths (RFC 1951, 3.2.2) of `n` symbols of frequencies
/// `freq`, none longer than `limit` bits, into `len`: 0 for a symbol that
/// does not occur.  The code is complete (Kraft's sum is 1): a lone symbol
/// gets a partner of length 1.  Exposed for its test.
void huffman_lengths(const unsigned* freq, int n, int limit, unsigned char* len);

}  // namespace hdrfilm
