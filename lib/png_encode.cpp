// PNG files with the deflate shared out among threads.
//
// OIIO 2.4's PNG writer hands every row to libpng, which filters and
// deflates the whole image on the calling thread: for a 2048x1024 8-bit
// frame at zlib level 1 that is about 105 ms of zlib's deflate alone
// (bench/formats), the slowest stage of a shot's last tool.  Neither OIIO
// nor libpng (nor libspng, tried: docs/formats.md) deflates in parallel.
//
// So OIIO's own PNG writer still writes everything but the compressed
// data: IHDR, oFFs, pHYs, sRGB/gAMA, tIME and the tEXt metadata, exactly
// as before.  Then the rows, given PNG's "sub" filter (the one libpng used
// here before, PNG spec section 9.2), are deflated in pieces, one per
// task, each piece primed with the 32 KiB before it (deflateSetDictionary)
// and ended on a byte boundary with a sync flush, so that the pieces join
// into one zlib stream (RFC 1950/1951) whose Adler-32 is combined from the
// pieces' (adler32_combine): how pigz compresses in parallel.  The rows
// come from one of two places:
//  - without alpha (png_from_rows): OIIO writes a one-row image of the same
//    spec, whose height in IHDR is then set; the rows are the samples the
//    tools converted (OIIO::convert_type, as OIIO's writer converts them);
//  - with alpha (png_recompress): OIIO writes the whole image with zlib
//    level 0 (stored blocks) and no filter, so that its own alpha
//    de-association and byte order stay in charge, and the stored blocks
//    are inflated back to rows (zlib, at memory speed).
// The pixels decode exactly as from OIIO's writer (tests/test_imageio.cpp
// checks both, and the chunks).
//
// A piece to be coded by Huffman coding alone ("huffman", or "auto" on
// noise) is coded by deflate_literals.h, two to four times as fast as
// zlib's Z_HUFFMAN_ONLY, in the same format.
//
// The strategy "auto" (hdrdither's default for dithered codes) picks zlib's Z_RLE or Z_HUFFMAN_ONLY
// for each piece: after the "sub" filter a dithered or noisy piece is bytes
// whose repeats LZ77 seldom finds, where Huffman coding alone is smaller
// and its deflate about a quarter faster, while flat areas (black borders,
// letterboxes, clipped whites) are long runs of one byte, which Huffman
// coding alone cannot write in less than a bit a byte and Z_RLE writes as a
// few matches. The line between them was drawn by measurement
// (bench/png-strategy, docs/formats.md): on 2048x1024 frames of the shared
// HDRIs, dithered and not, 8 and 16 bits, and with black bars and strips
// added (38 frames, 314 pieces of about 1 MiB), Huffman coding alone was
// the smaller up to 11.2 % of a piece's bytes in runs of 32 or more
// (png_long_run_share counts them by aligned words), Z_RLE from 2.7 %, and
// a line at 10 % gave 0.014 % more in all than the smaller of the two for
// every piece: 3.0 % less than rle alone, 2.0 % less than Huffman alone.
#include "png_encode.h"

#include "deflate_literals.h"
#include "hdrfilm/parallel.h"

#include <OpenImageIO/strutil.h>

#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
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

// "auto": each piece's strategy from its bytes (png_piece_strategy).
constexpr int kAutoStrategy = -1;

}  // namespace

double png_long_run_share(const unsigned char* p, size_t n)
{
    // The bytes in long runs of one value, counted by aligned 8-byte words:
    // a word is flat when its 8 bytes are equal, and a chain of at least
    // kLongRunWords flat words of one value counts whole.  (Byte by byte,
    // the test whether each byte equals the one before mispredicts on
    // noise about every other byte: about 15 ms of a 2048x1024 frame, as
    // much as Huffman coding saves.  A word's test is rarely mispredicted:
    // noise is almost never flat, a flat area almost always.)
    constexpr uint64_t kOnes = 0x0101010101010101ull;
    size_t in_runs = 0, chain = 0;
    uint64_t prev = 0;
    for (size_t k = 0; k < n / 8; ++k) {
        uint64_t w;
        std::memcpy(&w, p + 8 * k, 8);
        const bool flat = w == (w & 0xff) * kOnes;
        if (flat && chain > 0 && w == prev) {
            ++chain;
        } else {
            if (chain >= kLongRunWords)
                in_runs += 8 * chain;
            chain = flat ? 1 : 0;
        }
        prev = w;
    }
    if (chain >= kLongRunWords)
        in_runs += 8 * chain;
    return n > 0 ? double(in_runs) / double(n) : 0.0;
}

size_t png_piece_rows(size_t stride)
{
    // About 1 MiB each, so that two threads stay busy while the machine is
    // shared, and no more pieces than rows.
    return std::max<size_t>(1, (size_t(1) << 20) / stride);
}

int png_piece_strategy(const unsigned char* p, size_t n)
{
    return png_long_run_share(p, n) >= kRunShare ? Z_RLE : Z_HUFFMAN_ONLY;
}

namespace {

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
    if (strategy == kAutoStrategy)
        strategy = png_piece_strategy(raw + begin, end - begin);
    piece.size = end - begin;
    if (strategy == Z_HUFFMAN_ONLY && level > 0) {
        // Huffman coding alone, as zlib's Z_HUFFMAN_ONLY codes it (which
        // ignores the level but 0), two to four times as fast
        // (deflate_literals.h); the 32 KiB before the piece matter only to
        // matches, which it does not look for.
        deflate_literals(raw + begin, piece.size, last, piece.bytes);
        piece.ok = true;
        piece.adler = adler32(1L, raw + begin, uInt(piece.size));
        return;
    }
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

namespace {

int zlib_strategy(const std::string& strategy)
{
    return strategy == "auto"      ? kAutoStrategy
           : strategy == "rle"     ? Z_RLE
           : strategy == "huffman" ? Z_HUFFMAN_ONLY
                                   : Z_DEFAULT_STRATEGY;
}

// A PNG file's layout, as OIIO wrote it: where its image data starts and
// ends, and IHDR's fields.
struct PngLayout {
    size_t first_idat = 0, after_idat = 0, ihdr = 0;  // byte offsets
    uint32_t width = 0, height = 0;
    int bitdepth = 0, nch = 0;
    std::vector<unsigned char> zdata;  // the IDAT chunks' data, joined
};

bool parse_png(const std::vector<unsigned char>& png, PngLayout& l, std::string& err)
{
    static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (png.size() < 8 + 25 || std::memcmp(png.data(), kSig, 8) != 0) {
        err = "PNG writer gave no PNG";
        return false;
    }
    int colortype = -1;
    for (size_t pos = 8; pos + 12 <= png.size();) {
        const uint32_t n = get_be32(&png[pos]);
        if (n > png.size() - pos - 12) {
            err = "PNG writer gave a cut chunk";
            return false;
        }
        const unsigned char* type = &png[pos + 4];
        if (std::memcmp(type, "IHDR", 4) == 0 && n == 13) {
            l.ihdr = pos;
            l.width = get_be32(&png[pos + 8]);
            l.height = get_be32(&png[pos + 12]);
            l.bitdepth = png[pos + 16];
            colortype = png[pos + 17];
        }
        if (std::memcmp(type, "IDAT", 4) == 0) {
            if (!l.first_idat)
                l.first_idat = pos;
            l.zdata.insert(l.zdata.end(), &png[pos + 8], &png[pos + 8 + n]);
            l.after_idat = pos + 12 + n;
        }
        pos += 12 + size_t(n);
    }
    static const int kChannels[7] = {1, 0, 3, 0, 2, 0, 4};  // by PNG colour type
    l.nch = colortype >= 0 && colortype <= 6 ? kChannels[colortype] : 0;
    if (!l.first_idat || !l.ihdr || !l.width || !l.height || l.nch == 0
        || (l.bitdepth != 8 && l.bitdepth != 16)) {
        err = "PNG writer gave an unexpected layout";
        return false;
    }
    return true;
}

// The "sub" filter of one row in place (PNG spec 9.2: Sub(x) = Raw(x) -
// Raw(x - bpp), bytes modulo 256), from the end backwards, so that each
// byte is taken before it changes.
void sub_filter(unsigned char* px, size_t nbytes, size_t bpp)
{
    for (size_t i = nbytes; i-- > bpp;)
        px[i] = (unsigned char)(px[i] - px[i - bpp]);
}

// `png` with its image data replaced by `raw` (filtered rows, each with
// its filter byte) deflated in pieces on every thread; the chunks before
// and after the data kept.
bool replace_data(std::vector<unsigned char>& png, const PngLayout& l, const std::vector<unsigned char>& raw,
                  size_t stride, int level, int zstrategy, std::string& err)
{
    const size_t rows_per = png_piece_rows(stride);
    const size_t npieces = (l.height + rows_per - 1) / rows_per;
    std::vector<Piece> pieces(npieces);
    parallel_chunks(0, int64_t(npieces), 0, [&](int64_t p0, int64_t p1) {
        for (int64_t p = p0; p < p1; ++p) {
            const size_t begin = size_t(p) * rows_per * stride;
            const size_t end = std::min(raw.size(), (size_t(p) + 1) * rows_per * stride);
            deflate_piece(raw.data(), begin, end, size_t(p) + 1 == npieces, level, zstrategy, pieces[p]);
        }
    });
    // RFC 1950: CMF 0x78 (deflate, 32 KiB window), FLG with FLEVEL as zlib
    // sets it and FCHECK making CMF*256 + FLG a multiple of 31.
    const int flevel = level < 2 ? 0 : level < 6 ? 1 : level == 6 ? 2 : 3;
    unsigned char flg = (unsigned char)(flevel << 6);
    flg = (unsigned char)(flg + (31 - (0x78 * 256 + flg) % 31));
    std::vector<unsigned char> stream = {0x78, flg};
    uLong adler = 1;
    size_t total = 0;
    for (const Piece& piece : pieces)
        total += piece.bytes.size();
    stream.reserve(total + 6);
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

    // The file: OIIO's chunks before the data, the new data in IDAT chunks
    // of 256 KiB (any size is valid; libpng reads them all alike), and
    // OIIO's chunks after it (IEND).
    std::vector<unsigned char> out(png.begin(), png.begin() + long(l.first_idat));
    out.reserve(l.first_idat + stream.size() + (stream.size() >> 18) * 12 + 12
                + (png.size() - l.after_idat));
    for (size_t at = 0; at < stream.size(); at += size_t(1) << 18)
        put_chunk(out, "IDAT", stream.data() + at, std::min(stream.size() - at, size_t(1) << 18));
    out.insert(out.end(), png.begin() + long(l.after_idat), png.end());
    png.swap(out);
    return true;
}

}  // namespace

bool png_recompress(std::vector<unsigned char>& png, int level, const std::string& strategy,
                    std::string& err)
{
    PngLayout l;
    if (!parse_png(png, l, err))
        return false;
    const size_t bpp = size_t(l.nch) * size_t(l.bitdepth / 8);
    const size_t stride = 1 + size_t(l.width) * bpp;  // filter byte + row

    // The stored blocks back to rows (each row: filter 0, the bytes).
    std::vector<unsigned char> raw(stride * l.height);
    {
        z_stream zs;
        std::memset(&zs, 0, sizeof zs);
        if (inflateInit(&zs) != Z_OK) {
            err = "zlib: cannot start inflate";
            return false;
        }
        zs.next_in = l.zdata.data();
        zs.avail_in = uInt(l.zdata.size());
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
    std::vector<unsigned char>().swap(l.zdata);
    std::atomic<bool> unfiltered{true};
    parallel_chunks(0, int64_t(l.height), 0, [&](int64_t j0, int64_t j1) {
        for (int64_t j = j0; j < j1; ++j) {
            unsigned char* row = raw.data() + size_t(j) * stride;
            if (row[0] != 0)
                unfiltered = false;
            row[0] = 1;
            sub_filter(row + 1, stride - 1, bpp);
        }
    });
    if (!unfiltered) {
        err = "PNG writer's rows were filtered";
        return false;
    }
    return replace_data(png, l, raw, stride, level, zlib_strategy(strategy), err);
}

std::vector<unsigned char> png_filtered_rows(const unsigned char* rows, size_t width, size_t height, int nch,
                                             int bitdepth)
{
    // Each row: the filter byte, the samples (16-bit ones big-endian, as
    // PNG stores them), sub-filtered.
    const size_t bps = size_t(bitdepth / 8), bpp = size_t(nch) * bps;
    const size_t rowbytes = width * bpp, stride = 1 + rowbytes;
    std::vector<unsigned char> raw(stride * height);
    parallel_chunks(0, int64_t(height), 0, [&](int64_t j0, int64_t j1) {
        for (int64_t j = j0; j < j1; ++j) {
            unsigned char* row = raw.data() + size_t(j) * stride;
            const unsigned char* src = rows + size_t(j) * rowbytes;
            row[0] = 1;
            if (bps == 1) {
                std::memcpy(row + 1, src, rowbytes);
            } else {
                for (size_t i = 0; i < rowbytes; i += 2) {
                    uint16_t v;
                    std::memcpy(&v, src + i, 2);
                    row[1 + i] = (unsigned char)(v >> 8);
                    row[2 + i] = (unsigned char)v;
                }
            }
            sub_filter(row + 1, rowbytes, bpp);
        }
    });
    return raw;
}

bool png_from_rows(std::vector<unsigned char>& png, const unsigned char* rows, int height, int level,
                   const std::string& strategy, std::string& err)
{
    PngLayout l;
    if (!parse_png(png, l, err))
        return false;
    if (l.height != 1 || height < 1) {
        err = "PNG writer gave an unexpected layout";
        return false;
    }
    // IHDR gets the image's height, and its CRC again.
    l.height = uint32_t(height);
    for (int b = 0; b < 4; ++b)
        png[l.ihdr + 12 + size_t(b)] = (unsigned char)(l.height >> (24 - 8 * b));
    const uint32_t crc = uint32_t(crc32(0L, &png[l.ihdr + 4], 17));
    for (int b = 0; b < 4; ++b)
        png[l.ihdr + 21 + size_t(b)] = (unsigned char)(crc >> (24 - 8 * b));

    const size_t stride = 1 + size_t(l.width) * size_t(l.nch) * size_t(l.bitdepth / 8);
    const std::vector<unsigned char> raw = png_filtered_rows(rows, l.width, l.height, l.nch, l.bitdepth);
    return replace_data(png, l, raw, stride, level, zlib_strategy(strategy), err);
}

}  // namespace hdrfilm
