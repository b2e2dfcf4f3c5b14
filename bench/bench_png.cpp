// bench_png: how "auto" (lib/png_encode.cpp) chooses zlib's strategy for
// each piece of a PNG's rows, against both strategies on every piece.
//   bench_png FILE.png ...
// Each file's rows are "sub"-filtered and cut into pieces as the encoder
// filters and cuts them (png_filtered_rows, png_piece_rows); each piece is
// deflated at level 1 with Z_RLE and with Z_HUFFMAN_ONLY, primed with the
// 32 KiB before it (as the encoder primes it), and its share of bytes in
// long runs is the one png_piece_strategy() counts.  Prints a line per piece (share, the two
// sizes, the smaller), then the totals for every file: rle alone, Huffman
// alone, the smaller of the two for every piece, and the rule at several
// lines, kRunShare's among them.  bench/png-strategy makes the frames.
#include "png_encode.h"

#include <OpenImageIO/imageio.h>

#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <vector>

namespace {

size_t deflated_size(const unsigned char* raw, size_t begin, size_t end, int strategy)
{
    z_stream zs{};
    deflateInit2(&zs, 1, Z_DEFLATED, -15, 8, strategy);
    const size_t dict = std::min<size_t>(begin, 32768);
    if (dict)
        deflateSetDictionary(&zs, raw + begin - dict, uInt(dict));
    std::vector<unsigned char> out(deflateBound(&zs, uLong(end - begin)) + 16);
    zs.next_in = const_cast<unsigned char*>(raw + begin);
    zs.avail_in = uInt(end - begin);
    zs.next_out = out.data();
    zs.avail_out = uInt(out.size());
    deflate(&zs, Z_SYNC_FLUSH);
    const size_t n = zs.total_out;
    deflateEnd(&zs);
    return n;
}

}  // namespace

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_png FILE.png ...\n");
        return 2;
    }
    struct Row {
        double share;
        size_t rle, huff;
    };
    std::vector<Row> rows;
    for (int a = 1; a < argc; ++a) {
        auto in = OIIO::ImageInput::open(argv[a]);
        if (!in) {
            std::fprintf(stderr, "bench_png: %s: %s\n", argv[a], OIIO::geterror().c_str());
            return 1;
        }
        const OIIO::ImageSpec s = in->spec();
        const OIIO::TypeDesc t = s.format.size() == 1 ? OIIO::TypeUInt8 : OIIO::TypeUInt16;
        const size_t bps = t.size(), bpp = size_t(s.nchannels) * bps, rowbytes = size_t(s.width) * bpp;
        std::vector<unsigned char> px(rowbytes * size_t(s.height));
        in->read_image(0, 0, 0, s.nchannels, t, px.data());
        // The rows as the encoder deflates them, and its pieces.
        const size_t stride = 1 + rowbytes;
        const std::vector<unsigned char> raw
            = hdrfilm::png_filtered_rows(px.data(), size_t(s.width), size_t(s.height), s.nchannels, int(8 * bps));
        const size_t rows_per = hdrfilm::png_piece_rows(stride);
        for (size_t y0 = 0, k = 0; y0 < size_t(s.height); y0 += rows_per, ++k) {
            const size_t b = y0 * stride, e = std::min<size_t>(s.height, y0 + rows_per) * stride;
            Row r{hdrfilm::png_long_run_share(&raw[b], e - b), deflated_size(raw.data(), b, e, Z_RLE),
                  deflated_size(raw.data(), b, e, Z_HUFFMAN_ONLY)};
            std::printf("%s piece %zu: long runs %.4f, rle %zu, huffman %zu, %s\n", argv[a], k, r.share, r.rle,
                        r.huff, r.rle < r.huff ? "rle" : "huffman");
            rows.push_back(r);
        }
    }
    size_t rle = 0, huff = 0, best = 0;
    double huff_max = 0, rle_min = 1;  // the largest share where Huffman won, the smallest where rle did
    for (const Row& r : rows) {
        rle += r.rle, huff += r.huff, best += std::min(r.rle, r.huff);
        if (r.huff <= r.rle)
            huff_max = std::max(huff_max, r.share);
        else
            rle_min = std::min(rle_min, r.share);
    }
    std::printf("\n%zu pieces of %d files\n", rows.size(), argc - 1);
    std::printf("rle alone      %10zu bytes, %+.3f %% against the smaller per piece\n", rle, 100.0 * (double(rle) / double(best) - 1));
    std::printf("huffman alone  %10zu bytes, %+.3f %%\n", huff, 100.0 * (double(huff) / double(best) - 1));
    std::printf("smaller per piece %7zu bytes\n", best);
    std::printf("huffman smaller up to a share of %.4f; rle smaller from %.4f\n", huff_max, rle_min);
    for (double line : {0.05, 0.08, hdrfilm::kRunShare, 0.125, 0.15, 0.2}) {
        size_t n = 0;
        for (const Row& r : rows)
            n += r.share >= line ? r.rle : r.huff;
        std::printf("rule at %.3f%s %10zu bytes, %+.3f %%; against rle alone %+.2f %%, huffman alone %+.2f %%\n", line,
                    line == hdrfilm::kRunShare ? " (kRunShare)" : "            ", n, 100.0 * (double(n) / double(best) - 1),
                    100.0 * (double(n) / double(rle) - 1), 100.0 * (double(n) / double(huff) - 1));
    }
    return 0;
}
