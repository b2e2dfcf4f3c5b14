// PNG files with the deflate shared out among threads.
//
// OIIO 2.4's PNG writer hands every row to libpng, which filters and
// deflates the whole image on the calling thread: for a 2048x1024 8-bit
// frame at zlib level 1 that is about 105 ms of zlib's deflate alone
// (bench/formats), the slowest stage of a shot's last tool.  Neither OIIO
// nor libpng (nor libspng, tried: docs/formats.md) deflates in parallel.
//
// So the file is made in two steps, each by the libraries:
//  1. OIIO's own PNG writer writes it with zlib level 0 (stored blocks) and
//     no filter.  Everything but the compressed data therefore comes from
//     OIIO exactly as before: IHDR, oFFs, pHYs, sRGB/gAMA, tIME and the
//     tEXt metadata, the float -> integer conversion, the alpha
//     de-association, the byte order.
//  2. Its IDAT data is inflated back to the filtered rows (zlib; stored
//     blocks inflate at memory speed), the rows are given PNG's "sub"
//     filter (the one libpng used here before, PNG spec section 9.2), and
//     the rows are deflated in pieces, one per task, each piece primed with
//     the 32 KiB before it (deflateSetDictionary) and ended on a byte
//     boundary with a sync flush, so the pieces concatenate into one zlib
//     stream (RFC 1950/1951), whose Adler-32 is combined from the pieces'
//     (adler32_combine).  This is how pigz compresses in parallel.
// The pixels decode exactly as from OIIO's writer (tests/test_imageio.cpp
// checks both, and the chunks).
#include "png_encode.h"

#include "hdrfilm/parallel.h"

#include <OpenImageIO/strutil.h>

#include <zlib.h>

#include <algorithm>
#include <cstring>

using namespace OIIO;

namespace hdrfilm {

namespace {

uint32_t get_be32(const unsigned char* p)
{
    return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3];
}

void put_be32(std::vector<unsigned char>& out, uint32_t v)
{
    const unsigned char b[4] = {(unsigned char)(v >> 24), (unsigned char)(v >> 16),
                                (unsigned char)(v >> 8), (unsigned char)v};
    out.insert(out.end(), b, b + 4);
}

void put_chunk(std::vector<unsigned char>& out, const char* type, const unsigned char* data,
               size_t size)
{
    put_be32(out, uint32_t(size));
    const size_t at = out.size();
    out.insert(out.end(), type, type + 4);
    out.insert(out.end(), data, data + size);
    put_be32(out, uint32_t(crc32(0L, out.data() + at, uInt(size + 4))));
}

// The deflate of rows [r0, r1) of `raw` (rows of `stride` bytes), primed
// with up to 32 KiB of the data before it; the last piece ends the stream.
struct Piece {
    std::vector<unsigned char> bytes;
    uLong adler = 1;
    size_t size = 0;
    bool ok = false;
};

void deflate_piece(const unsigned char* raw, size_t begin, size_t end, bool last, int level,
                   int strategy, Piece& piece)
{
    z_stream zs;
    std::memset(&zs, 0, sizeof zs);
    // Raw deflate (negative window bits): the zlib header and trailer are
    // written once for the whole stream.
    if (deflateInit2(&zs, level, Z_DEFLATED, -15, 8, strategy) != Z_OK)
        return;
    const size_t dict = std::min<size_t>(begin, 32768);
    if (dict && deflateSetDictionary(&zs, raw + begin - dict, uInt(dict)) != Z_OK) {
        deflateEnd(&zs);
        return;
    }
    piece.size = end - begin;
    piece.bytes.resize(deflateBound(&zs, uLong(piece.size)) + 16);
    zs.next_in = const_cast<unsigned char*>(raw + begin);
    zs.avail_in = uInt(piece.size);
    zs.next_out = piece.bytes.data();
    zs.avail_out = uInt(piece.bytes.size());
    const int r = deflate(&zs, last ? Z_FINISH : Z_SYNC_FLUSH);
    piece.ok = last ? r == Z_STREAM_END : (r == Z_OK && zs.avail_in == 0);
    piece.bytes.resize(piece.bytes.size() - zs.avail_out);
    deflateEnd(&zs);
    piece.adler = adler32(1L, raw + begin, uInt(piece.size));
}

}  // namespace

bool png_recompress(std::vector<unsigned char>& png, int level, const std::string& strategy,
                    std::string& err)
{
    const int zstrategy = strategy == "rle" ? Z_RLE : strategy == "huffman" ? Z_HUFFMAN_ONLY
                                                                             : Z_DEFAULT_STRATEGY;
    static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (png.size() < 8 + 25 || std::memcmp(png.data(), kSig, 8) != 0) {
        err = "PNG writer gave no PNG";
        return false;
    }
    // The chunks around the IDAT run are kept as OIIO wrote them.
    size_t first_idat = 0, after_idat = 0, pos = 8;
    std::vector<unsigned char> zdata;
    uint32_t width = 0, height = 0;
    int bitdepth = 0, colortype = 0;
    while (pos + 12 <= png.size()) {
        const uint32_t n = get_be32(&png[pos]);
        if (n > png.size() - pos - 12) {
            err = "PNG writer gave a cut chunk";
            return false;
        }
        const unsigned char* type = &png[pos + 4];
        if (std::memcmp(type, "IHDR", 4) == 0 && n == 13) {
            width = get_be32(&png[pos + 8]);
            height = get_be32(&png[pos + 12]);
            bitdepth = png[pos + 16];
            colortype = png[pos + 17];
        }
        if (std::memcmp(type, "IDAT", 4) == 0) {
            if (!first_idat)
                first_idat = pos;
            zdata.insert(zdata.end(), &png[pos + 8], &png[pos + 8 + n]);
            after_idat = pos + 12 + n;
        }
        pos += 12 + size_t(n);
    }
    static const int kChannels[7] = {1, 0, 3, 0, 2, 0, 4};  // by PNG colour type
    const int nch = colortype >= 0 && colortype <= 6 ? kChannels[colortype] : 0;
    if (!first_idat || !width || !height || nch == 0 || (bitdepth != 8 && bitdepth != 16)) {
        err = "PNG writer gave an unexpected layout";
        return false;
    }
    const size_t bpp = size_t(nch) * size_t(bitdepth / 8);
    const size_t stride = 1 + size_t(width) * bpp;  // filter byte + row
    const size_t rawsize = stride * height;

    // 2a. The stored blocks back to rows (each row: filter 0, the bytes).
    std::vector<unsigned char> raw(rawsize);
    {
        z_stream zs;
        std::memset(&zs, 0, sizeof zs);
        if (inflateInit(&zs) != Z_OK) {
            err = "zlib: cannot start inflate";
            return false;
        }
        zs.next_in = zdata.data();
        zs.avail_in = uInt(zdata.size());
        zs.next_out = raw.data();
        zs.avail_out = uInt(raw.size());
        const int r = inflate(&zs, Z_FINISH);
        const bool ok = r == Z_STREAM_END && zs.avail_out == 0;
        inflateEnd(&zs);
        if (!ok) {
            err = "PNG writer's data does not inflate to its rows";
            return false;
        }
    }
    std::vector<unsigned char>().swap(zdata);

    // 2b. The "sub" filter, every row on its own (PNG spec 9.2:
    // Sub(x) = Raw(x) - Raw(x - bpp), bytes modulo 256), backwards so that
    // each row is filtered in place.
    parallel_chunks(0, int64_t(height), 0, [&](int64_t j0, int64_t j1) {
        for (int64_t j = j0; j < j1; ++j) {
            unsigned char* row = raw.data() + size_t(j) * stride;
            if (row[0] != 0)
                continue;  // not the unfiltered row asked for: left as it is
            row[0] = 1;
            unsigned char* px = row + 1;
            for (size_t i = stride - 1; i-- > bpp;)
                px[i] = (unsigned char)(px[i] - px[i - bpp]);
        }
    });
    for (uint32_t j = 0; j < height; ++j)
        if (raw[size_t(j) * stride] != 1) {
            err = "PNG writer's rows were filtered";
            return false;
        }

    // 2c. Deflate in pieces of whole rows: about 1 MiB each, so that two
    // threads stay busy while the machine is shared, and no more pieces
    // than rows.
    const size_t rows_per = std::max<size_t>(1, (size_t(1) << 20) / stride);
    const size_t npieces = (height + rows_per - 1) / rows_per;
    std::vector<Piece> pieces(npieces);
    parallel_chunks(0, int64_t(npieces), 0, [&](int64_t p0, int64_t p1) {
        for (int64_t p = p0; p < p1; ++p) {
            const size_t begin = size_t(p) * rows_per * stride;
            const size_t end = std::min(rawsize, (size_t(p) + 1) * rows_per * stride);
            deflate_piece(raw.data(), begin, end, size_t(p) + 1 == npieces, level,
                          zstrategy, pieces[p]);
        }
    });
    // RFC 1950: CMF 0x78 (deflate, 32 KiB window), FLG with FLEVEL as zlib
    // sets it and FCHECK making CMF*256 + FLG a multiple of 31.
    const int flevel = level < 2 ? 0 : level < 6 ? 1 : level == 6 ? 2 : 3;
    unsigned char flg = (unsigned char)(flevel << 6);
    flg = (unsigned char)(flg + (31 - (0x78 * 256 + flg) % 31));
    std::vector<unsigned char> stream = {0x78, flg};
    uLong adler = 1;
    for (const Piece& piece : pieces) {
        if (!piece.ok) {
            err = "zlib: deflate failed";
            return false;
        }
        stream.insert(stream.end(), piece.bytes.begin(), piece.bytes.end());
        adler = adler32_combine(adler, piece.adler, z_off_t(piece.size));
    }
    put_be32(stream, uint32_t(adler));
    std::vector<Piece>().swap(pieces);
    std::vector<unsigned char>().swap(raw);

    // The file: OIIO's chunks before the data, the new data in IDAT chunks
    // of 256 KiB (any size is valid; libpng reads them all alike), and
    // OIIO's chunks after it (IEND).
    std::vector<unsigned char> out(png.begin(), png.begin() + long(first_idat));
    out.reserve(first_idat + stream.size() + (stream.size() >> 18) * 12 + 12
                + (png.size() - after_idat));
    for (size_t at = 0; at < stream.size(); at += size_t(1) << 18)
        put_chunk(out, "IDAT", stream.data() + at,
                  std::min(stream.size() - at, size_t(1) << 18));
    out.insert(out.end(), png.begin() + long(after_idat), png.end());
    png.swap(out);
    return true;
}

}  // namespace hdrfilm
