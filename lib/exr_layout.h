// An OpenEXR part's chunks as its header gives them ("OpenEXR File Layout"),
// shared by the stream framing (framestream.cpp) and the input check
// (inputcheck.cpp), which both count a part's chunks and bound their sizes
// from headers they do not trust.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>

namespace hdrfilm {
namespace exr {

/// Saturating arithmetic for sizes that come from untrusted headers.
inline uint64_t sat_add(uint64_t a, uint64_t b)
{
    return a > std::numeric_limits<uint64_t>::max() - b ? std::numeric_limits<uint64_t>::max() : a + b;
}
inline uint64_t sat_mul(uint64_t a, uint64_t b)
{
    return (a != 0 && b > std::numeric_limits<uint64_t>::max() / a) ? std::numeric_limits<uint64_t>::max()
                                                                      : a * b;
}

/// Scan lines per chunk of each compression: NO, RLE, ZIPS, ZIP, PIZ, PXR24,
/// B44, B44A, DWAA, DWAB (OpenEXR's compression enum, in order).
inline constexpr int kLinesPerChunk[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
inline constexpr int kCompressions = int(sizeof(kLinesPerChunk) / sizeof(kLinesPerChunk[0]));

/// floor(log2(x)), or ceil(log2(x)) if `up`, for x >= 1 (OpenEXR's
/// roundLog2, the number of mipmap/ripmap levels).
inline int round_log2(uint64_t x, bool up)
{
    int f = 0;
    while ((x >> f) > 1)
        ++f;
    return (up && (uint64_t(1) << f) < x) ? f + 1 : f;
}

/// The size of level `l` of a dimension of `size` pixels (OpenEXR's rule).
inline uint64_t level_size(uint64_t size, int l, bool up)
{
    uint64_t s = size >> l;
    if (up && (s << l) < size)
        ++s;
    return std::max<uint64_t>(s, 1);
}

/// A flat part's chunks: how many, the levels of a tiled part in x and y
/// (1 and 1 for scanlines and ONE_LEVEL), and the most bytes one chunk's
/// pixels take uncompressed.
struct Chunks {
    uint64_t count = 0, raw_max = 0;
    int levels_x = 1, levels_y = 1;
};

/// From the header's data window size, compression (an index below
/// kCompressions), and for tiled parts the tile size, level mode (0 one
/// level, 1 mipmap, 2 ripmap) and rounding.
inline Chunks chunks(uint64_t width, uint64_t height, uint64_t bytes_per_pixel, int compression,
                     bool tiled, uint64_t tile_w, uint64_t tile_h, int level_mode, bool round_up)
{
    Chunks c;
    if (!tiled) {
        const uint64_t lines = uint64_t(kLinesPerChunk[compression]);
        c.count = (height + lines - 1) / lines;
        c.raw_max = sat_mul(sat_mul(bytes_per_pixel, width), std::min(lines, height));
        return c;
    }
    if (level_mode == 1)
        c.levels_x = c.levels_y = round_log2(std::max(width, height), round_up) + 1;
    else if (level_mode == 2) {
        c.levels_x = round_log2(width, round_up) + 1;
        c.levels_y = round_log2(height, round_up) + 1;
    }
    for (int ly = 0; ly < c.levels_y; ++ly)
        for (int lx = 0; lx < c.levels_x; ++lx) {
            if (level_mode == 1 && lx != ly)
                continue;
            const uint64_t lw = level_size(width, lx, round_up);
            const uint64_t lh = level_size(height, ly, round_up);
            c.count = sat_add(c.count, sat_mul((lw + tile_w - 1) / tile_w, (lh + tile_h - 1) / tile_h));
        }
    c.raw_max = sat_mul(sat_mul(bytes_per_pixel, std::min(tile_w, width)), std::min(tile_h, height));
    return c;
}

}  // namespace exr
}  // namespace hdrfilm
