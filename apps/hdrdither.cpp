// hdrdither: display-encoded values -> integer code values, dithered before
// quantizing.  The algorithm is lib/dither.cpp.
#include "hdrfilm/dither.h"
#include "hdrfilm/tool.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>

using namespace hdrfilm;

int main(int argc, const char** argv)
{
    Tool tool("hdrdither", "map display values to code values and dither before quantizing",
              "hdrgamma render.exr | hdrdither --bits 8 -o frame.png");
    DitherParams p;
    std::string seed;
    int bits = 0, maxval = 0;
    auto& ap = tool.args();
    ap.separator("hdrdither options (1.0 in = the maximum code value):");
    tool.num_arg("--bits", "B", &bits, 1, 16)
        .help("Bits per sample: 8 (default), 10, 12 or 16 (default: -d's, when given)");
    tool.num_arg("--max-value", "V", &maxval, 1, 65535)
        .help("Maximum code value instead of --bits (pbrt's maxDisplayValue, e.g. 255)");
    tool.choice_arg("--method", "M", &p.method, kDitherMethods)
        .help("none, uniform, tpdf, ordered, bluenoise (default), floyd-steinberg");
    tool.num_arg("--amplitude", "A", &p.amplitude, 0, 16)
        .help("Noise amplitude in code values: adds 2*A*(U-0.5) (default 0.5)");
    ap.arg("--seed %s:N", &seed).help("Noise seed (default: derived from the output name)");
    tool.parse(argc, argv);
    tool.set_frame_copies(2);  // the peak measured at 2K and 8K (docs/scale.md)
    if (bits && maxval)
        tool.usage_error("--bits and --max-value are alternatives; give one");
    if (bits && bits != 8 && bits != 10 && bits != 12 && bits != 16)
        tool.usage_error("--bits: " + std::to_string(bits) + " is not 8, 10, 12 or 16");
    // -d uintN is the file's depth: without --bits it sets the code values
    // (-d uint10 = --bits 10), with them it must hold them.  -d half/float
    // store q / max value.
    const OIIO::TypeDesc dt = tool.data_type();
    const int dbits = dt == OIIO::TypeUInt8 ? 8 : dt == OIIO::TypeUInt16 ? (tool.data_bits() ? tool.data_bits() : 16) : 0;
    if (maxval || bits || dbits)
        p.max_value = maxval ? maxval : (1 << (bits ? bits : dbits)) - 1;
    if (dbits && p.max_value > (1 << dbits) - 1)
        tool.usage_error(OIIO::Strutil::fmt::format("-d {} holds code values up to {}, not {}",
            data_type_name(tool.data_type(), tool.data_bits()), (1 << dbits) - 1, p.max_value));
    // Each frame's seed: its output file's name (without the folder, so a
    // shot written elsewhere is the same), or on a stream the name "-" and
    // its frame number, so the noise differs from frame to frame
    // and the same command gives the same bytes.
    const bool given = !seed.empty();
    const uint64_t fixed = given ? uint64_t(tool.integer("--seed", seed, 0, INT64_MAX)) : 0;

    // The container: 8 bits up to 255 levels, else 16; the file stores q.
    WriteOptions wo;
    wo.format = tool.output() == "-" ? (tool.format().empty() ? "png" : tool.format()) : "";
    std::string fmt = wo.format.empty() ? format_from_extension(tool.output()) : wo.format;
    const bool float_file = fmt == "exr" || fmt == "pfm" || fmt == "hdr";
    if (!float_file) {
        wo.dtype = p.max_value <= 255 ? OIIO::TypeUInt8 : OIIO::TypeUInt16;
        int b = 0;
        while ((1 << b) - 1 < p.max_value)
            ++b;
        if (b != 8 && b != 16 && (fmt == "dpx" || fmt == "tiff"))
            wo.bits = b;
        if (fmt == "jpeg" && p.max_value > 255)
            tool.usage_error("JPEG holds 8 bits; use --bits 8 or a .png, .tif or .dpx output");
    }
    // A PNG of dithered codes: "auto" rather than PNG's rle, zlib's
    // Huffman coding alone for each piece of rows that is noise, whose
    // repeats LZ77 seldom finds, and rle for one with long runs (black
    // bars, clipped whites): on the shared HDRIs' dithered frames 2.5 %
    // smaller files and a faster deflate (lib/png_encode.cpp,
    // docs/formats.md).  --compression decides when given.
    const bool noise = p.method == DitherMethod::FloydSteinberg
                       || (p.method != DitherMethod::None && p.amplitude > 0);
    if (fmt == "png" && noise)
        wo.compression = "auto";

    tool.run([&](Frame& f) {
        DitherParams fp = p;
        fp.seed = given ? fixed : seed_from_string(OIIO::Filesystem::filename(f.output));
        if (f.output == "-" || given)
            fp.seed += uint64_t(f.number - 1) * 0x9E3779B97F4A7C15ull;
        if (tool.verbose())
            std::fprintf(stderr, "hdrdither: method %s, max value %d, amplitude %g, seed %llu\n",
                         dither_method_name(fp.method), fp.max_value, fp.amplitude,
                         (unsigned long long)fp.seed);
        if (!dither(f.image, f.image, fp, {}, tool.threads()))
            tool.fail(f.label, f.image.geterror());
        tool.mark("dither");
    }, wo);
    return kExitOk;
}
