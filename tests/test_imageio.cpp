// Image I/O: formats, PFM writer, stream round trips, atomic writes, limits.
#include "hdrfilm/imageio.h"
#include "deflate_literals.h"
#include "exr_decode.h"
#include "png_encode.h"
#include "util.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <Imath/half.h>
#include <zlib.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <fcntl.h>
#include <unistd.h>

using namespace hdrfilm;
using namespace hdrfilm_test;
using OIIO::ImageBuf;

namespace {

std::string temp_dir()
{
    static std::string dir = [] {
        char tmpl[] = "/tmp/hdrfilm-test-XXXXXX";
        return std::string(mkdtemp(tmpl));
    }();
    return dir;
}

std::vector<unsigned char> slurp(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    return std::vector<unsigned char>(std::istreambuf_iterator<char>(f), {});
}

void expect_same_pixels(const ImageBuf& a, const ImageBuf& b, int nch)
{
    ASSERT_EQ(a.spec().width, b.spec().width);
    ASSERT_EQ(a.spec().height, b.spec().height);
    for (int y = 0; y < a.spec().height; ++y)
        for (int x = 0; x < a.spec().width; ++x)
            for (int c = 0; c < nch; ++c)
                ASSERT_EQ(px(a, a.spec().x + x, a.spec().y + y, c),
                          px(b, b.spec().x + x, b.spec().y + y, c))
                    << x << "," << y << "," << c;
}

}  // namespace

TEST(DetectFormat, MagicBytes)
{
    auto det = [](const std::string& s) {
        return detect_format(reinterpret_cast<const unsigned char*>(s.data()), s.size());
    };
    EXPECT_EQ(det(std::string("\x76\x2f\x31\x01\x02", 5)), "openexr");
    EXPECT_EQ(det("#?RADIANCE\n"), "hdr");
    EXPECT_EQ(det("#?RGBE\n"), "hdr");
    EXPECT_EQ(det("PF\n1 1\n-1\n"), "pfm");
    EXPECT_EQ(det("Pf\n1 1\n-1\n"), "pfm");
    EXPECT_EQ(det(std::string("II*\0", 4)), "tiff");
    EXPECT_EQ(det(std::string("MM\0*", 4)), "tiff");
    EXPECT_EQ(det("\x89PNG\r\n\x1a\n"), "png");
    EXPECT_EQ(det("P6\n"), "pnm");
    EXPECT_EQ(det("hello world"), "");
    EXPECT_EQ(det(""), "");
    EXPECT_EQ(det("P"), "");
}

TEST(Pfm, RoundTripThroughOIIOReaderRGB)
{
    // Asymmetric values: a row flip or a channel swap would show.
    ImageBuf img = make_image(5, 3, 3, [](int x, int y, int c) {
        return float(x) + 10.0f * y + 100.0f * c - 7.25f;
    });
    std::vector<unsigned char> bytes;
    std::string err;
    ASSERT_TRUE(encode_pfm(img, bytes, err)) << err;
    ASSERT_EQ(std::string(bytes.begin(), bytes.begin() + 3), "PF\n");
    // The data block is exactly w*h*3 floats after the header.
    std::string head = "PF\n5 3\n-1.0\n";
    EXPECT_EQ(bytes.size(), head.size() + 5 * 3 * 3 * sizeof(float));
    // First stored row is the bottom one (y = 2).
    float first;
    memcpy(&first, bytes.data() + head.size(), sizeof(float));
    EXPECT_EQ(first, 0.0f + 10.0f * 2 - 7.25f);

    std::string path = temp_dir() + "/rgb.pfm";
    ASSERT_TRUE(write_image(img, path, {}, err)) << err;
    ImageBuf back(path);  // OIIO's own PFM reader
    ASSERT_TRUE(back.read(0, 0, true, OIIO::TypeFloat)) << back.geterror();
    EXPECT_EQ(back.nchannels(), 3);
    expect_same_pixels(img, back, 3);
}

TEST(Pfm, GreyAndRGBA)
{
    ImageBuf grey = make_image(4, 2, 1, [](int x, int y, int) { return x * 0.5f - y; });
    std::string err, path = temp_dir() + "/grey.pfm";
    ASSERT_TRUE(write_image(grey, path, {}, err)) << err;
    EXPECT_EQ(slurp(path)[1], 'f');
    ImageBuf back(path);
    ASSERT_TRUE(back.read(0, 0, true, OIIO::TypeFloat));
    EXPECT_EQ(back.nchannels(), 1);
    expect_same_pixels(grey, back, 1);

    ImageBuf rgba = make_image(3, 3, 4, [](int x, int y, int c) { return x + y * 3 + c * 0.25f; });
    ASSERT_TRUE(write_image(rgba, temp_dir() + "/rgba.pfm", {}, err)) << err;
    ImageBuf back4(temp_dir() + "/rgba.pfm");
    ASSERT_TRUE(back4.read(0, 0, true, OIIO::TypeFloat));
    EXPECT_EQ(back4.nchannels(), 3);
    expect_same_pixels(rgba, back4, 3);

    ImageBuf two = make_image(2, 2, 2, [](int, int, int) { return 1.0f; });
    std::vector<unsigned char> bytes;
    EXPECT_FALSE(encode_pfm(two, bytes, err));
}

TEST(Stream, ExrRoundTripIsExactAndKeepsMetadata)
{
    ImageBuf img = make_image(7, 4, 4, [](int x, int y, int c) {
        return c == 3 ? 0.5f : hash01(x, y, c) * 1000.0f - 3.0f;
    });
    OIIO::ImageSpec& s = img.specmod();
    s.channelnames = {"R", "G", "B", "A"};
    s.alpha_channel = 3;
    s.attribute("oiio:ColorSpace", "ACEScg");
    s.attribute("renderTime", 12.5f);
    s.attribute("Software", "a renderer");
    std::vector<unsigned char> bytes;
    std::string err;
    WriteOptions wo;
    wo.format = "exr";
    ASSERT_TRUE(encode_image(img, wo, bytes, err)) << err;

    // Any OpenEXR reader takes the stream: float32, uncompressed.
    std::string path = temp_dir() + "/stream.exr";
    { std::ofstream(path, std::ios::binary).write((const char*)bytes.data(), bytes.size()); }
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().format, OIIO::TypeFloat);
    EXPECT_EQ(in->spec().get_string_attribute("compression"), "none");
    in->close();

    ImageBuf back;
    ASSERT_TRUE(read_image_from_memory(bytes, back, err)) << err;
    expect_same_pixels(img, back, 4);
    EXPECT_EQ(back.spec().channelnames, s.channelnames);
    EXPECT_EQ(back.spec().alpha_channel, 3);
    EXPECT_EQ(back.spec().get_string_attribute("oiio:ColorSpace"), "ACEScg");
    EXPECT_EQ(back.spec().get_float_attribute("renderTime"), 12.5f);
    EXPECT_EQ(back.spec().get_string_attribute("Software"), "a renderer");
}

TEST(Stream, DataWindowSurvives)
{
    OIIO::ImageSpec spec(4, 3, 3, OIIO::TypeFloat);
    spec.x = 10, spec.y = 20;
    spec.full_x = 0, spec.full_y = 0, spec.full_width = 64, spec.full_height = 48;
    ImageBuf img(spec);
    OIIO::ImageBufAlgo::fill(img, {1.0f, 2.0f, 3.0f});
    std::vector<unsigned char> bytes;
    std::string err;
    ASSERT_TRUE(encode_image(img, {}, bytes, err)) << err;
    ImageBuf back;
    ASSERT_TRUE(read_image_from_memory(bytes, back, err)) << err;
    EXPECT_EQ(back.spec().x, 10);
    EXPECT_EQ(back.spec().y, 20);
    EXPECT_EQ(back.spec().full_width, 64);
    EXPECT_EQ(back.spec().full_height, 48);
    expect_same_pixels(img, back, 3);
}

TEST(Read, UntaggedIsLinRec709AndLinearIsRenamed)
{
    ImageBuf img = make_image(2, 2, 3, [](int, int, int) { return 0.25f; });
    std::string err, path = temp_dir() + "/untagged.pfm";
    ASSERT_TRUE(write_image(img, path, {}, err));
    ImageBuf back;
    ASSERT_TRUE(read_image(path, back, err)) << err;
    EXPECT_EQ(back.spec().get_string_attribute("oiio:ColorSpace"), kDefaultColorSpace);
}

// The core-library fast path must give the same pixels as OIIO's default
// reader for every compression it is used on, and DWAB must still read.
TEST(Read, OpenExrCorePathIsIdentical)
{
    std::string err;
    ImageBuf ref(source_path("data/courtyard.exr"));  // DWAB
    ASSERT_TRUE(ref.read(0, 0, true, OIIO::TypeFloat)) << ref.geterror();
    ImageBuf ours;
    ASSERT_TRUE(read_image(source_path("data/courtyard.exr"), ours, err)) << err;
    expect_same_pixels(ref, ours, 3);

    for (const char* comp : {"none", "rle", "zip", "zips"}) {
        std::string path = temp_dir() + "/core_" + comp + ".exr";
        WriteOptions wo;
        wo.compression = comp;
        ASSERT_TRUE(write_image(ref, path, wo, err)) << err;
        ImageBuf a(path);
        ASSERT_TRUE(a.read(0, 0, true, OIIO::TypeFloat));
        ImageBuf b;
        ASSERT_TRUE(read_image(path, b, err)) << err;
        expect_same_pixels(a, b, 3);
        expect_same_pixels(ref, b, 3);
    }
}

// read_opened reads float files natively into the frame, other uniform
// types in bands through its own scratch, mixed channel types through
// OIIO: each gives the floats OIIO's own converting read gives.  The image
// is taller than one band (4 MiB of native rows) so the bands' seams are
// crossed, with a data window away from the origin.
TEST(Read, EveryPixelTypeMatchesOIIOsConvertingRead)
{
    std::string err;
    OIIO::ImageSpec spec(1500, 1200, 4, OIIO::TypeFloat);
    spec.x = 7, spec.y = -3;
    spec.channelnames = {"R", "G", "B", "A"};
    spec.alpha_channel = 3;
    ImageBuf src(spec);
    for (int y = 0; y < spec.height; ++y)
        for (int x = 0; x < spec.width; ++x) {
            float* p = static_cast<float*>(src.pixeladdr(spec.x + x, spec.y + y));
            p[0] = 0.25f + 3.0f * float(x) / spec.width;   // > 1: half and float keep it
            p[1] = float((x * 7 + y * 13) % 1000) / 999.0f;
            p[2] = float(y) / spec.height;
            p[3] = 1.0f;  // opaque: PNG's alpha association changes nothing
        }
    struct Case {
        const char* file;
        OIIO::TypeDesc type;
        std::vector<OIIO::TypeDesc> channel_types;
    };
    const Case cases[] = {
        {"float.exr", OIIO::TypeFloat, {}},
        {"half.exr", OIIO::TypeHalf, {}},
        {"mixed.exr", OIIO::TypeHalf, {OIIO::TypeHalf, OIIO::TypeFloat, OIIO::TypeHalf, OIIO::TypeFloat}},
        {"u16.tif", OIIO::TypeUInt16, {}},
        {"u8.png", OIIO::TypeUInt8, {}},
    };
    for (const Case& c : cases) {
        const std::string path = temp_dir() + "/types_" + c.file;
        OIIO::ImageSpec out = spec;
        out.set_format(c.type);
        out.channelformats = c.channel_types;
        auto o = OIIO::ImageOutput::create(path);
        ASSERT_TRUE(o && o->open(path, out)) << c.file;
        ASSERT_TRUE(o->write_image(OIIO::TypeFloat, src.localpixels())) << c.file;
        o->close();
        ImageBuf ref(path);
        ASSERT_TRUE(ref.read(0, 0, true, OIIO::TypeFloat)) << c.file << ": " << ref.geterror();
        ImageBuf ours;
        ASSERT_TRUE(read_image(path, ours, err)) << c.file << ": " << err;
        EXPECT_EQ(ours.spec().format, OIIO::TypeFloat) << c.file;
        EXPECT_EQ(ours.roi(), ref.roi()) << c.file;
        SCOPED_TRACE(c.file);
        expect_same_pixels(ref, ours, 4);
    }
}

// exr::decode_scanlines against OpenEXR's own decoder (OIIO's read): ZIP,
// ZIPS and uncompressed, half, float and mixed channels, layers whose names
// sort apart from OIIO's channel order, a data window off the origin, a
// height that is not a whole number of chunks, and a chunk of noise that
// packing does not shrink (stored raw).  decode_scanlines is called
// directly, so a file it declined could not pass unnoticed; then read_image
// and the read from memory, which use it.
TEST(Read, ScanlineExrDecodedAsOpenExrDecodesIt)
{
    std::string err;
    OIIO::ImageSpec spec(333, 77, 5, OIIO::TypeFloat);
    spec.x = -5, spec.y = 12;
    spec.channelnames = {"R", "G", "B", "A", "diffuse.Z"};
    spec.alpha_channel = 3;
    ImageBuf src(spec);
    uint32_t rng = 12345;
    for (int y = 0; y < spec.height; ++y)
        for (int x = 0; x < spec.width; ++x) {
            float* p = static_cast<float*>(src.pixeladdr(spec.x + x, spec.y + y));
            rng = rng * 1664525u + 1013904223u;
            const bool noise = y < 16;  // the first ZIP chunk: incompressible
            p[0] = noise ? float(rng >> 8) * 1e-3f : 0.5f + float(x) / 100;
            p[1] = -float(y) * 0.25f;
            p[2] = noise ? float(rng & 0xffff) : 1e-6f * float(x * y);
            p[3] = 0.75f;
            p[4] = 1000.0f + float(x);
        }
    struct Case {
        const char* name;
        const char* compression;
        OIIO::TypeDesc type;
        std::vector<OIIO::TypeDesc> channel_types;
    };
    const Case cases[] = {
        {"zip_float", "zip", OIIO::TypeFloat, {}},
        {"zips_float", "zips", OIIO::TypeFloat, {}},
        {"zip_half", "zip", OIIO::TypeHalf, {}},
        {"zips_mixed", "zips", OIIO::TypeHalf,
         {OIIO::TypeHalf, OIIO::TypeFloat, OIIO::TypeHalf, OIIO::TypeHalf, OIIO::TypeFloat}},
        {"none_float", "none", OIIO::TypeFloat, {}},
        {"none_half", "none", OIIO::TypeHalf, {}},
        {"none_mixed", "none", OIIO::TypeHalf,
         {OIIO::TypeFloat, OIIO::TypeHalf, OIIO::TypeFloat, OIIO::TypeHalf, OIIO::TypeHalf}},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.name);
        const std::string path = temp_dir() + "/zipdec_" + c.name + ".exr";
        OIIO::ImageSpec out = spec;
        out.set_format(c.type);
        out.channelformats = c.channel_types;
        out.attribute("compression", c.compression);
        auto o = OIIO::ImageOutput::create(path);
        ASSERT_TRUE(o && o->open(path, out));
        ASSERT_TRUE(o->write_image(OIIO::TypeFloat, src.localpixels()));
        o->close();
        ImageBuf ref(path);
        ASSERT_TRUE(ref.read(0, 0, true, OIIO::TypeFloat)) << ref.geterror();
        const std::vector<unsigned char> bytes = slurp(path);
        std::vector<float> px(size_t(spec.width) * spec.height * spec.nchannels, -1.0f);
        ASSERT_TRUE(exr::decode_scanlines(bytes.data(), bytes.size(), ref.nativespec(), px.data(), 0));
        ImageBuf ours_direct(ref.spec(), px.data());
        expect_same_pixels(ref, ours_direct, spec.nchannels);
        ImageBuf ours;
        ASSERT_TRUE(read_image(path, ours, err)) << err;
        expect_same_pixels(ref, ours, spec.nchannels);
        // From memory, as a stream's frame is read.
        ImageBuf mem;
        ASSERT_TRUE(read_image_from_memory(bytes, mem, err)) << err;
        expect_same_pixels(ref, mem, spec.nchannels);

        // A damaged chunk (packed: its zlib stream; uncompressed: its size
        // field): decode_scanlines declines, and the read fails in one line
        // (OpenEXR's message) instead of returning garbage.
        std::vector<unsigned char> bad = bytes;
        const bool plain = std::string(c.compression) == "none";
        size_t row_bytes = 0;
        for (int i = 0; i < spec.nchannels; ++i)
            row_bytes += spec.width * (c.channel_types.empty() ? c.type : c.channel_types[i]).size();
        // the last line's chunk: its y, its size, the line
        const size_t last_chunk_size_field = bytes.size() - row_bytes - 4;
        bad[plain ? last_chunk_size_field : bad.size() - 20] ^= 0x5a;
        EXPECT_FALSE(exr::decode_scanlines(bad.data(), bad.size(), ref.nativespec(), px.data(), 0));
        ImageBuf damaged;
        EXPECT_FALSE(read_image_from_memory(bad, damaged, err));
        EXPECT_FALSE(err.empty());
        EXPECT_EQ(err.find('\n'), std::string::npos) << err;
        // Truncated inside the offset table or a chunk: declined too.
        for (size_t cut : {size_t(400), bytes.size() / 2, bytes.size() - 1})
            EXPECT_FALSE(exr::decode_scanlines(bytes.data(), cut, ref.nativespec(), px.data(), 0)) << cut;
    }
    // Not its kind: PIZ.
    const std::string plain = temp_dir() + "/zipdec_piz.exr";
    WriteOptions wo;
    wo.compression = "piz";
    ASSERT_TRUE(write_image(src, plain, wo, err)) << err;
    const std::vector<unsigned char> pb = slurp(plain);
    std::vector<float> px(size_t(spec.width) * spec.height * spec.nchannels);
    EXPECT_FALSE(exr::decode_scanlines(pb.data(), pb.size(), spec, px.data(), 0));
}

// ZIP's predictor undone 16 bytes at a time gives the bytes of the plain
// loop (OpenEXR's, "Technical Introduction": each byte the one before plus
// it, less 128, then the two halves interleaved), for every length around
// the vector's and past it, on random bytes and on runs that wrap.
TEST(Read, UnpredictIsThePlainLoop)
{
    uint32_t rng = 99;
    std::vector<size_t> sizes;
    for (size_t n = 0; n <= 70; ++n)
        sizes.push_back(n);
    sizes.push_back(100003);
    for (size_t n : sizes) {
        for (int kind = 0; kind < 2; ++kind) {
            std::vector<unsigned char> in(n);
            for (size_t i = 0; i < n; ++i) {
                rng = rng * 1664525u + 1013904223u;
                in[i] = kind == 0 ? static_cast<unsigned char>(rng >> 24) : (i % 7 ? 255 : 3);
            }
            std::vector<unsigned char> plain = in, want(n), got(n, 0xaa);
            for (size_t i = 1; i < n; ++i)
                plain[i] = static_cast<unsigned char>(plain[i - 1] + plain[i] - 128);
            for (size_t i = 0; i < n; ++i)
                want[i] = i % 2 == 0 ? plain[i / 2] : plain[(n + 1) / 2 + i / 2];
            std::vector<unsigned char> work = in;
            exr::unpredict(work.data(), n, got.data());
            EXPECT_EQ(got, want) << "n " << n << " kind " << kind;
        }
    }
}

TEST(Read, AbsurdHeaderIsRefusedBeforeAllocating)
{
    std::string s = "PF\n100000 100000\n-1.0\n";
    s += std::string(64, '\0');
    std::vector<unsigned char> bytes(s.begin(), s.end());
    ImageBuf img;
    std::string err;
    EXPECT_FALSE(read_image_from_memory(bytes, img, err));
    EXPECT_NE(err.find("max-pixels"), std::string::npos) << err;

    ReadOptions small;
    small.max_pixels = 3;
    ImageBuf two = make_image(2, 2, 3, [](int, int, int) { return 1.0f; });
    std::vector<unsigned char> enc;
    ASSERT_TRUE(encode_image(two, {}, enc, err));
    EXPECT_FALSE(read_image_from_memory(enc, img, err, small));
    small.max_pixels = 4;
    EXPECT_TRUE(read_image_from_memory(enc, img, err, small)) << err;
}

TEST(Read, BadDataGivesOneLineErrors)
{
    ImageBuf img;
    std::string err;
    EXPECT_FALSE(read_image(temp_dir() + "/does-not-exist.exr", img, err));
    EXPECT_EQ(err, "no such file");
    EXPECT_FALSE(read_image(temp_dir(), img, err));
    EXPECT_NE(err.find("folder"), std::string::npos);

    std::vector<unsigned char> garbage(1000, 'x');
    EXPECT_FALSE(read_image_from_memory(garbage, img, err));
    EXPECT_NE(err.find("not an image"), std::string::npos);

    // A truncated EXR: the header and half the pixels.
    ImageBuf big = make_image(64, 64, 3, [](int x, int y, int c) { return hash01(x, y, c); });
    std::vector<unsigned char> enc;
    ASSERT_TRUE(encode_image(big, {}, enc, err));
    enc.resize(enc.size() / 2);
    EXPECT_FALSE(read_image_from_memory(enc, img, err));
    EXPECT_FALSE(err.empty());
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
}

// An uncompressed TIFF whose blocks are shorter than their pixels, or whose
// block offsets and sizes disagree in number, is refused before OIIO reads
// it (OIIO 2.4 would give black pixels after allocating what the header
// claims): lib/inputcheck.cpp.  The same file, whole, reads.
TEST(Read, TiffBlocksShorterThanTheirPixelsAreRefused)
{
    ImageBuf src = make_image(64, 37, 3, [](int x, int y, int c) { return hash01(x, y, c); });
    const std::string path = temp_dir() + "/strips.tif";
    src.specmod().attribute("tiff:RowsPerStrip", 8);
    WriteOptions wo;  // uncompressed: hdrfilm's TIFF default
    wo.dtype = OIIO::TypeUInt8;
    std::string err;
    ASSERT_TRUE(write_image(src, path, wo, err)) << err;
    std::vector<unsigned char> f = slurp(path);
    ASSERT_EQ(f[0], 'I');  // little-endian, as OIIO writes on this machine
    auto u16 = [&](size_t at) { return unsigned(f[at]) | (unsigned(f[at + 1]) << 8); };
    auto u32 = [&](size_t at) { return uint32_t(u16(at)) | (uint32_t(u16(at + 2)) << 16); };
    const size_t ifd = u32(4);
    size_t counts_entry = 0;
    for (unsigned i = 0; i < u16(ifd); ++i)
        if (u16(ifd + 2 + 12 * i) == 279)
            counts_entry = ifd + 2 + 12 * i;
    ASSERT_NE(counts_entry, 0u);
    ASSERT_EQ(u32(counts_entry + 4), 5u);  // 37 rows in strips of 8
    ImageBuf img;
    ASSERT_TRUE(read_image_from_memory(f, img, err)) << err;

    // The first strip's size one byte short of its 8 rows of 64 x 3 bytes.
    std::vector<unsigned char> shorter = f;
    const unsigned type = u16(counts_entry + 2);  // SHORT or LONG
    ASSERT_TRUE(type == 3 || type == 4);
    const size_t first = u32(counts_entry + 8);
    ASSERT_EQ(type == 3 ? u16(first) : u32(first), 8u * 64 * 3);
    shorter[first] = 0xff;  // 1535, little-endian
    shorter[first + 1] = 0x05;
    EXPECT_FALSE(read_image_from_memory(shorter, img, err));
    EXPECT_EQ(err, "truncated TIFF file (block 1 of 5 holds 1535 bytes, its pixels need 1536)");
    // Five offsets, one size.
    std::vector<unsigned char> one = f;
    one[counts_entry + 4] = 1;
    EXPECT_FALSE(read_image_from_memory(one, img, err));
    EXPECT_EQ(err, "damaged TIFF file (5 block offsets but 1 block sizes)");
}

// A DPX header claiming user data or an image offset past the file's end is
// refused before OIIO's reader allocates them (lib/inputcheck.cpp; OIIO
// 2.4.7 allocates the user data at the size the header claims).
TEST(Read, DpxHeaderPointingPastTheFileIsRefused)
{
    ImageBuf src = make_image(16, 8, 3, [](int x, int y, int c) { return hash01(x, y, c); });
    WriteOptions wo;
    wo.dtype = OIIO::TypeUInt16;
    wo.bits = 10;
    std::string err, path = temp_dir() + "/u.dpx";
    ASSERT_TRUE(write_image(src, path, wo, err)) << err;
    const std::vector<unsigned char> f = slurp(path);
    ImageBuf img;
    ASSERT_TRUE(read_image_from_memory(f, img, err)) << err;
    const bool big = f[0] == 'S';  // "SDPX" big-endian, "XPDS" little-endian
    auto put = [big](std::vector<unsigned char>& b, int at, uint32_t v) {
        for (int i = 0; i < 4; ++i)
            b[size_t(at + i)] = (unsigned char)(v >> (big ? 24 - 8 * i : 8 * i));
    };
    std::vector<unsigned char> user = f;
    put(user, 32, 875442720u);
    EXPECT_FALSE(read_image_from_memory(user, img, err));
    EXPECT_EQ(err, "damaged DPX file (its header claims 875442720 bytes of user data in a file of "
                       + std::to_string(f.size()) + ")");
    std::vector<unsigned char> offset = f;
    put(offset, 4, uint32_t(f.size() + 1));
    EXPECT_FALSE(read_image_from_memory(offset, img, err));
    EXPECT_NE(err.find("truncated DPX file (its image data starts at byte"), std::string::npos) << err;
}

TEST(Write, FailureLeavesExistingFileUntouched)
{
    std::string path = temp_dir() + "/keep.pfm";
    { std::ofstream(path) << "precious"; }
    ImageBuf two = make_image(2, 2, 2, [](int, int, int) { return 1.0f; });
    std::string err;
    EXPECT_FALSE(write_image(two, path, {}, err));  // 2 channels: no PFM
    std::vector<unsigned char> now = slurp(path);
    EXPECT_EQ(std::string(now.begin(), now.end()), "precious");
    // and no temporary is left beside it
    std::vector<std::string> files;
    OIIO::Filesystem::get_directory_entries(temp_dir(), files);
    for (const auto& f : files)
        EXPECT_EQ(OIIO::Filesystem::filename(f).find(".keep.pfm."), std::string::npos) << f;

    EXPECT_FALSE(write_image(two, temp_dir() + "/no/such/dir/x.exr", {}, err));
    EXPECT_NE(err.find("does not exist"), std::string::npos);
    EXPECT_FALSE(write_image(two, temp_dir() + "/x.unknownext", {}, err));
}

TEST(Write, FormatsByExtension)
{
    EXPECT_EQ(format_from_extension("a.EXR"), "exr");
    EXPECT_EQ(format_from_extension("a.tif"), "tiff");
    EXPECT_EQ(format_from_extension("dir.d/a.jpeg"), "jpeg");
    EXPECT_EQ(format_from_extension("a.ppm"), "pnm");
    EXPECT_EQ(format_from_extension("noext"), "");
}

// ---------------------------------------------------------------- -d, --compression

TEST(WriteOptions, DataTypeNames)
{
    for (const char* name : {"half", "float", "uint8", "uint16", "uint10", "uint12"}) {
        OIIO::TypeDesc t;
        int bits = -1;
        ASSERT_TRUE(parse_data_type(name, t, bits)) << name;
        EXPECT_EQ(data_type_name(t, bits), name);
    }
    OIIO::TypeDesc t;
    int bits = 0;
    ASSERT_TRUE(parse_data_type("uint10", t, bits));
    EXPECT_EQ(t, OIIO::TypeUInt16);
    EXPECT_EQ(bits, 10);
    EXPECT_FALSE(parse_data_type("int8", t, bits));
    EXPECT_FALSE(parse_data_type("", t, bits));
}

TEST(WriteOptions, ImpossibleCombinationsAreRefused)
{
    auto ok = [](const std::string& fmt, const std::string& type, const std::string& comp,
                 int quality = 0) {
        WriteOptions o;
        if (!type.empty()) {
            EXPECT_TRUE(parse_data_type(type, o.dtype, o.bits));
        }
        o.compression = comp;
        o.quality = quality;
        std::string err;
        bool r = check_write_options(fmt, o, err);
        EXPECT_EQ(r, err.empty()) << err;
        return r;
    };
    EXPECT_TRUE(ok("exr", "half", "piz"));
    EXPECT_TRUE(ok("exr", "float", "zip:9"));
    EXPECT_TRUE(ok("exr", "", "dwaa:45"));
    EXPECT_FALSE(ok("exr", "uint8", ""));
    EXPECT_FALSE(ok("exr", "", "zip:0"));
    EXPECT_FALSE(ok("exr", "", "piz:4"));
    EXPECT_FALSE(ok("exr", "", "lzw"));
    EXPECT_FALSE(ok("exr", "", "", 90));
    EXPECT_TRUE(ok("png", "uint16", "zip:0"));
    EXPECT_TRUE(ok("png", "uint8", "7"));
    EXPECT_FALSE(ok("png", "float", ""));
    EXPECT_FALSE(ok("png", "uint10", ""));
    EXPECT_FALSE(ok("png", "", "zip:10"));
    EXPECT_TRUE(ok("tiff", "uint12", "lzw"));
    EXPECT_FALSE(ok("tiff", "half", ""));
    EXPECT_TRUE(ok("dpx", "uint10", ""));
    EXPECT_FALSE(ok("dpx", "", "zip"));
    EXPECT_TRUE(ok("jpeg", "uint8", "", 90));
    EXPECT_FALSE(ok("jpeg", "uint16", ""));
    EXPECT_FALSE(ok("jpeg", "", "zip"));
    EXPECT_FALSE(ok("pfm", "half", ""));
    EXPECT_FALSE(ok("pnm", "uint16", ""));
    std::string err;
    WriteOptions o;
    o.compression = "lz4";
    EXPECT_FALSE(check_write_options("exr", o, err));
    EXPECT_NE(err.find("none, rle, zip[:1-9], zips[:1-9], piz, pxr24, b44, b44a"), std::string::npos) << err;
}

TEST(WriteOptions, DefaultCompressions)
{
    EXPECT_EQ(default_compression("exr", true), "none");  // the stream
    EXPECT_EQ(default_compression("exr", true, OIIO::TypeHalf), "none");
    EXPECT_EQ(default_compression("exr", false), "none");  // float files
    EXPECT_EQ(default_compression("exr", false, OIIO::TypeHalf), "piz");
    EXPECT_EQ(default_compression("tiff", false), "none");  // docs/formats.md says why
    EXPECT_EQ(default_compression("png", false), "rle");
    EXPECT_EQ(default_compression("dpx", false), "");
}

// Half's largest finite value is 65504 = (2 - 2^-10) * 2^15; --nonfinite
// decides what becomes of values beyond it.
TEST(WriteOptions, HalfOverflowFollowsNonfinite)
{
    const float v[] = {1e6f, -1e6f, 65504.0f, 65505.0f, 1.0f, -3.0f};
    auto img = [&] { return make_image(6, 1, 1, [&](int x, int, int) { return v[x]; }); };
    ImageBuf fix = img(), black = img(), keep = img();
    EXPECT_EQ(fit_half_range(fix, Nonfinite::Fix), 3);
    EXPECT_EQ(fit_half_range(black, Nonfinite::Black), 3);
    EXPECT_EQ(fit_half_range(keep, Nonfinite::Keep), 3);
    const float want_fix[] = {65504.0f, -65504.0f, 65504.0f, 65504.0f, 1.0f, -3.0f};
    const float want_black[] = {0.0f, 0.0f, 65504.0f, 0.0f, 1.0f, -3.0f};
    for (int x = 0; x < 6; ++x) {
        EXPECT_EQ(px(fix, x, 0, 0), want_fix[x]);
        EXPECT_EQ(px(black, x, 0, 0), want_black[x]);
        EXPECT_EQ(px(keep, x, 0, 0), v[x]);
    }
    // Written as half, the fixed image is finite and exact; kept, 1e6 is Inf.
    std::string err, path = temp_dir() + "/fit.exr";
    WriteOptions wo;
    wo.dtype = OIIO::TypeHalf;
    ASSERT_TRUE(write_image(fix, path, wo, err)) << err;
    ImageBuf back;
    ASSERT_TRUE(read_image(path, back, err)) << err;
    for (int x = 0; x < 6; ++x)
        EXPECT_EQ(px(back, x, 0, 0), want_fix[x]);
    ASSERT_TRUE(write_image(keep, path, wo, err)) << err;
    ASSERT_TRUE(read_image(path, back, err)) << err;
    EXPECT_TRUE(std::isinf(px(back, 0, 0, 0)));
}

namespace {

// Random values, and below them exact code values q / (2^bits - 1).
ImageBuf test_pattern(int bits)
{
    const float m = float((1 << bits) - 1);
    return make_image(37, 11, 3, [&](int x, int y, int c) {
        float u = hash01(x, y, c);
        return y < 5 ? u : std::round(u * m) / m;
    });
}

ImageBuf read_back(const std::string& path)
{
    ImageBuf b;
    std::string err;
    EXPECT_TRUE(read_image(path, b, err)) << path << ": " << err;
    return b;
}

}  // namespace

// Every format x data type: what is read back is the value quantised as a
// formula says (round(v * (2^bits - 1)), half's rounding, the float
// itself), and the same as the file OIIO's writer makes with its own
// defaults (the encoder hdrfilm used before these options).
TEST(WriteOptions, EveryFormatAndTypeRoundTrips)
{
    struct Case {
        const char* ext;
        const char* type;
        int bits;  // significant bits; 0: float, -1: half
    };
    const Case cases[] = {
        {"exr", "float", 0},   {"exr", "half", -1},   {"tif", "float", 0},  {"pfm", "float", 0},
        {"png", "uint8", 8},   {"png", "uint16", 16}, {"tif", "uint8", 8},  {"tif", "uint16", 16},
        {"tif", "uint10", 10}, {"tif", "uint12", 12}, {"dpx", "uint8", 8},  {"dpx", "uint10", 10},
        {"dpx", "uint12", 12}, {"dpx", "uint16", 16}, {"ppm", "uint8", 8},
        {"dpx", "float", 0},
    };
    for (const Case& k : cases) {
        SCOPED_TRACE(std::string(k.ext) + " " + k.type);
        ImageBuf src = test_pattern(k.bits > 0 ? k.bits : 10);
        WriteOptions wo;
        ASSERT_TRUE(parse_data_type(k.type, wo.dtype, wo.bits));
        std::string err, path = temp_dir() + "/rt_" + k.type + "." + k.ext;
        ASSERT_TRUE(write_image(src, path, wo, err)) << err;
        ImageBuf back = read_back(path);
        const double m = k.bits > 0 ? double((1 << k.bits) - 1) : 0;
        for (int y = 0; y < 11; ++y)
            for (int x = 0; x < 37; ++x)
                for (int c = 0; c < 3; ++c) {
                    const float v = px(src, x, y, c), b = px(back, x, y, c);
                    if (k.bits == 0) {
                        ASSERT_EQ(b, v) << x << "," << y << "," << c;
                    } else if (k.bits < 0) {
                        ASSERT_EQ(b, float(half(v))) << x << "," << y << "," << c;
                    } else {
                        // The code value: round(v * m) exactly for code values
                        // (rows 5 up) and for 8 and 16 bits; random values
                        // within one for 10 and 12 bits (OIIO's 16 -> 10/12
                        // step truncates).
                        const long q = std::lround(b * m), want = std::lround(v * float(m));  // in float, as OIIO
                        ASSERT_NEAR(b, q / m, 1.0 / 65535);  // 10/12-bit reads: bits replicated to 16
                        if (y >= 5 || k.bits == 8 || k.bits == 16)
                            ASSERT_EQ(q, want) << x << "," << y << "," << c;
                        else
                            ASSERT_LE(std::abs(q - want), 1) << x << "," << y << "," << c;
                    }
                }
        if (std::string(k.ext) == "pfm")
            continue;  // OIIO 2.4 has no PFM writer
        ImageBuf plain = src.copy(OIIO::TypeFloat);
        plain.specmod().attribute("oiio:BitsPerSample", k.bits > 0 ? k.bits : 0);
        const std::string ref = temp_dir() + "/ref_" + k.type + "." + k.ext;
        ASSERT_TRUE(plain.write(ref, wo.dtype)) << plain.geterror();
        expect_same_pixels(read_back(ref), back, 3);
    }
}

TEST(WriteOptions, CompressionIsReadBackAndLossless)
{
    ImageBuf src = test_pattern(16);
    for (const char* c : {"none", "rle", "zip", "zips", "piz", "zip:1", "zip:9"}) {
        for (const char* t : {"float", "half"}) {
            SCOPED_TRACE(std::string(c) + " " + t);
            WriteOptions wo;
            wo.compression = c;
            ASSERT_TRUE(parse_data_type(t, wo.dtype, wo.bits));
            std::string err, path = temp_dir() + "/comp.exr";
            ASSERT_TRUE(write_image(src, path, wo, err)) << err;
            auto in = OIIO::ImageInput::open(path);
            ASSERT_TRUE(in);
            std::string name = c;
            EXPECT_EQ(in->spec().get_string_attribute("compression"), name.substr(0, name.find(':')));
            in->close();
            ImageBuf back = read_back(path);
            ImageBuf want = src.copy(wo.dtype).copy(OIIO::TypeFloat);
            expect_same_pixels(want, back, 3);
        }
    }
    for (const char* c : {"none", "lzw", "zip"}) {
        WriteOptions wo;
        wo.compression = c;
        wo.dtype = OIIO::TypeUInt16;
        std::string err, path = temp_dir() + "/comp.tif";
        ASSERT_TRUE(write_image(src, path, wo, err)) << err;
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in);
        EXPECT_EQ(in->spec().get_string_attribute("compression"), c);
        in->close();
        expect_same_pixels(read_back(path), src.copy(OIIO::TypeUInt16).copy(OIIO::TypeFloat), 3);
    }
    // The stream: uncompressed float unless asked.
    std::vector<unsigned char> bytes;
    std::string err;
    ASSERT_TRUE(encode_image(src, {}, bytes, err)) << err;
    ImageBuf back;
    ASSERT_TRUE(read_image_from_memory(bytes, back, err)) << err;
    expect_same_pixels(src, back, 3);
    const size_t float_size = bytes.size();
    WriteOptions half;
    half.dtype = OIIO::TypeHalf;
    ASSERT_TRUE(encode_image(src, half, bytes, err)) << err;
    EXPECT_LT(bytes.size(), float_size * 6 / 10);
}

namespace {

// A PNG file's chunks: (type, data) in file order.
std::vector<std::pair<std::string, std::vector<unsigned char>>> png_chunks(const std::string& path)
{
    const std::vector<unsigned char> f = slurp(path);
    std::vector<std::pair<std::string, std::vector<unsigned char>>> chunks;
    for (size_t p = 8; p + 12 <= f.size();) {
        const size_t n = (size_t(f[p]) << 24) | (size_t(f[p + 1]) << 16) | (size_t(f[p + 2]) << 8) | f[p + 3];
        chunks.emplace_back(std::string(f.begin() + long(p) + 4, f.begin() + long(p) + 8),
                            std::vector<unsigned char>(f.begin() + long(p) + 8, f.begin() + long(p + 8 + n)));
        p += 12 + n;
    }
    return chunks;
}

}  // namespace

// PNG files deflated on every thread (lib/png_encode.cpp) against OIIO's own
// writer: the same pixels, every chunk but the image data byte for byte the
// same, and image data that zlib itself inflates (which checks the stream's
// Adler-32) to rows of the size IHDR gives, all "sub"-filtered.  Sizes from
// one row to several deflate pieces (about 1 MiB each), grey and RGB (the
// one-row path) and grey-alpha and RGBA with partial alpha (the stored
// path: OIIO de-associates it), 8 and 16 bits, every compression that
// takes this path.
TEST(WriteOptions, PngDeflatedInPiecesMatchesOIIOsWriter)
{
    struct Case {
        int w, h, nch;
        const char* type;
    };
    const Case cases[] = {{1, 1, 3, "uint8"},     {37, 11, 1, "uint8"},   {37, 11, 2, "uint16"},
                          {301, 97, 4, "uint8"},  {1031, 700, 3, "uint8"}, {700, 1031, 4, "uint16"},
                          {2048, 3, 3, "uint8"},  {513, 300, 3, "uint16"}, {37, 11, 1, "uint16"}};
    for (const Case& k : cases) {
        ImageBuf src(OIIO::ImageSpec(k.w, k.h, k.nch, OIIO::TypeFloat));
        if (k.nch == 2 || k.nch == 4)
            src.specmod().alpha_channel = k.nch - 1;
        src.specmod().attribute("ImageDescription", "a test pattern");
        src.specmod().attribute("oiio:ColorSpace", "sRGB");
        // Smooth ramps with noise in the low bits, and alpha from 0 to 1
        // (associated: colour scaled by it).
        std::vector<float> pixels(size_t(k.w) * k.h * k.nch);
        uint32_t rng = 12345;
        for (int y = 0; y < k.h; ++y)
            for (int x = 0; x < k.w; ++x) {
                const bool alpha = k.nch == 2 || k.nch == 4;
                const float a = alpha ? float(x % 17) / 16 : 1.0f;
                for (int c = 0; c < k.nch; ++c) {
                    rng = rng * 1664525u + 1013904223u;
                    float v = float(x + 2 * y + 7 * c) / float(k.w + 2 * k.h + 21)
                              + float(rng >> 24) / 255.0f * 0.02f;
                    pixels[(size_t(y) * k.w + x) * k.nch + c]
                        = alpha && c == k.nch - 1 ? a : std::min(1.0f, v) * a;
                }
            }
        src.set_pixels(src.roi(), OIIO::TypeFloat, pixels.data());
        WriteOptions type;
        ASSERT_TRUE(parse_data_type(k.type, type.dtype, type.bits));
        const std::string ref = temp_dir() + "/oiio.png";
        ASSERT_TRUE(src.write(ref, type.dtype)) << src.geterror();
        const ImageBuf want = read_back(ref);
        for (const char* comp : {"zip:1", "zip:3", "rle", "huffman", "auto"}) {
            SCOPED_TRACE(std::to_string(k.w) + "x" + std::to_string(k.h) + "x" + std::to_string(k.nch) + " "
                         + k.type + " " + comp);
            WriteOptions wo = type;
            wo.compression = comp;
            std::string err, ours = temp_dir() + "/pieces.png";
            ASSERT_TRUE(write_image(src, ours, wo, err)) << err;
            expect_same_pixels(want, read_back(ours), k.nch);

            auto a = png_chunks(ours), b = png_chunks(ref);
            std::vector<unsigned char> zdata;
            auto strip = [&](decltype(a)& chunks, bool keep) {
                decltype(a) rest;
                for (auto& c : chunks)
                    if (c.first != "IDAT")
                        rest.push_back(c);
                    else if (keep)
                        zdata.insert(zdata.end(), c.second.begin(), c.second.end());
                chunks.swap(rest);
            };
            strip(a, true);
            strip(b, false);
            ASSERT_EQ(a.size(), b.size());
            for (size_t i = 0; i < a.size(); ++i) {
                EXPECT_EQ(a[i].first, b[i].first);
                EXPECT_TRUE(a[i].second == b[i].second) << a[i].first;
            }
            const size_t bpp = size_t(k.nch) * (std::string(k.type) == "uint8" ? 1 : 2);
            const size_t stride = 1 + size_t(k.w) * bpp;
            std::vector<unsigned char> rows(stride * size_t(k.h) + 1);
            uLongf n = uLongf(rows.size());
            ASSERT_EQ(uncompress(rows.data(), &n, zdata.data(), uLong(zdata.size())), Z_OK);
            ASSERT_EQ(n, stride * size_t(k.h));
            for (int y = 0; y < k.h; ++y)
                ASSERT_EQ(rows[size_t(y) * stride], 1) << "row " << y << " not sub-filtered";
        }
    }
}

// "auto" (png_encode.h): Z_RLE for a piece with at least a tenth of its
// bytes in runs of one value 32 bytes long or more, aligned, else Huffman
// coding alone.
TEST(PngEncode, AutoStrategyFromLongRuns)
{
    const size_t n = size_t(1) << 20;
    std::mt19937_64 rng;
    std::vector<unsigned char> noise(n);
    for (auto& b : noise)
        b = (unsigned char)(rng() % 5);  // the small differences of a dithered frame's rows
    EXPECT_EQ(png_piece_strategy(noise.data(), n), Z_HUFFMAN_ONLY);
    const std::vector<unsigned char> flat(n, 0);
    EXPECT_EQ(png_piece_strategy(flat.data(), n), Z_RLE);
    // Noise with aligned runs of 64 bytes of one value over a share of it.
    auto with_runs = [&](double share, size_t run, unsigned char value) {
        std::vector<unsigned char> v = noise;
        const size_t runs = size_t(share * double(n) / double(run));
        const size_t step = n / runs / 8 * 8;
        for (size_t r = 0; r < runs; ++r)
            std::fill(v.begin() + long(r * step), v.begin() + long(r * step + run), value);
        return png_piece_strategy(v.data(), n);
    };
    EXPECT_EQ(with_runs(0.12, 64, 0), Z_RLE);
    EXPECT_EQ(with_runs(0.12, 64, 255), Z_RLE);
    EXPECT_EQ(with_runs(0.08, 64, 0), Z_HUFFMAN_ONLY);
    // Runs of 24 bytes (three words) are not long, however many.
    EXPECT_EQ(with_runs(0.5, 24, 0), Z_HUFFMAN_ONLY);
    EXPECT_EQ(with_runs(0.5, 32, 0), Z_RLE);
}

// With "auto" a frame whose top is black and the rest dithered is smaller
// than with either strategy alone (each piece takes the one that suits it),
// and decodes to the same pixels.
TEST(PngEncode, AutoIsSmallerThanEitherStrategyAlone)
{
    const int w = 1024, h = 768;
    std::mt19937_64 rng(7);
    std::vector<float> pixels(size_t(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const int code = y < h / 3 ? 0 : 20 + (x + y + 40 * c) * 200 / (w + h) + int(rng() % 3) - 1;
                pixels[(size_t(y) * w + x) * 3 + c] = float(code) / 255.0f;
            }
    ImageBuf src(OIIO::ImageSpec(w, h, 3, OIIO::TypeFloat));
    src.set_pixels(src.roi(), OIIO::TypeFloat, pixels.data());
    std::map<std::string, size_t> size;
    ImageBuf first;
    for (const char* comp : {"rle", "huffman", "auto"}) {
        WriteOptions wo;
        wo.compression = comp;
        std::string err, path = temp_dir() + "/auto_" + comp + ".png";
        ASSERT_TRUE(write_image(src, path, wo, err)) << err;
        size[comp] = slurp(path).size();
        ImageBuf back = read_back(path);
        if (first.initialized())
            expect_same_pixels(first, back, 3);
        else
            first = back.copy(OIIO::TypeFloat);
    }
    EXPECT_LT(size["auto"], size["rle"]);
    EXPECT_LT(size["auto"], size["huffman"]);
}

// huffman_lengths: no code longer than the limit, and a complete code
// (Kraft's sum 2^-len over the symbols exactly 1), on frequencies that make
// an unlimited tree deeper than the limit (Fibonacci: depth n - 1), equal
// ones, a lone symbol (given a partner) and random ones; absent symbols 0.
TEST(PngEncode, HuffmanLengthsAreLimitedAndComplete)
{
    std::mt19937_64 rng(3);
    std::vector<std::vector<unsigned>> sets;
    std::vector<unsigned> fib(257, 0);
    unsigned a = 1, b = 1;
    for (int i = 0; i < 30; ++i, std::swap(a, b), b += a)
        fib[size_t(i) * 7] = a;
    sets.push_back(fib);
    std::vector<unsigned> fib19(257, 0);  // for the 19-symbol code, limit 7
    a = 1, b = 1;
    for (int i = 0; i < 19; ++i, std::swap(a, b), b += a)
        fib19[size_t(i)] = a;
    sets.push_back(fib19);
    sets.push_back(std::vector<unsigned>(257, 5));
    std::vector<unsigned> lone(257, 0);
    lone[256] = 1;
    sets.push_back(lone);
    std::vector<unsigned> skewed(257, 1);
    skewed[0] = 4000000000u;
    sets.push_back(skewed);
    for (int k = 0; k < 20; ++k) {
        std::vector<unsigned> r(257);
        for (auto& f : r)
            f = rng() % 3 == 0 ? 0 : unsigned(rng() % (1u << (rng() % 31)));
        sets.push_back(r);
    }
    for (size_t k = 0; k < sets.size(); ++k) {
        for (int limit : {15, 7}) {
            const int n = limit == 7 ? 19 : 257;
            std::vector<unsigned char> len(static_cast<size_t>(n), 0);
            huffman_lengths(sets[k].data(), n, limit, len.data());
            double kraft = 0;
            int used = 0, present = 0;
            for (int i = 0; i < n; ++i) {
                present += sets[k][static_cast<size_t>(i)] != 0;
                const int l = len[static_cast<size_t>(i)];
                EXPECT_LE(l, limit) << "set " << k << " symbol " << i;
                if (sets[k][static_cast<size_t>(i)] != 0) {
                    EXPECT_GT(l, 0) << "set " << k << " symbol " << i;
                }
                if (l > 0) {
                    kraft += std::ldexp(1.0, -l);
                    ++used;
                }
            }
            if (present == 0) {
                EXPECT_EQ(used, 0) << "set " << k;
                continue;
            }
            EXPECT_GE(used, 2) << "set " << k;
            EXPECT_EQ(kraft, 1.0) << "set " << k << " limit " << limit;
        }
    }
}

// deflate_literals: pieces coded one by one and joined (a zlib header, the
// pieces, the Adler-32 of all) inflate with zlib to the input, for empty,
// one-byte, random, one-valued, skewed and block-sized data cut anywhere;
// each piece but the last ends with the sync marker 00 00 ff ff.  On the
// small differences of a dithered frame's rows it is no larger than zlib's
// own Huffman coding alone (Z_HUFFMAN_ONLY) by more than 0.5 %.
TEST(PngEncode, LiteralDeflateInflatesToItsInput)
{
    std::mt19937_64 rng(11);
    std::vector<std::vector<unsigned char>> inputs;
    inputs.push_back({});
    inputs.push_back({42});
    std::vector<unsigned char> v(200003);
    for (auto& c : v)
        c = (unsigned char)rng();
    inputs.push_back(v);
    inputs.push_back(std::vector<unsigned char>(100000, 7));
    for (auto& c : v)
        c = (unsigned char)(rng() % 1000 == 0 ? rng() : rng() % 3);
    inputs.push_back(v);
    std::vector<unsigned char> blocks(2 * kLiteralBlock);
    for (auto& c : blocks)
        c = (unsigned char)(rng() % 17);
    inputs.push_back(blocks);
    for (size_t k = 0; k < inputs.size(); ++k) {
        const std::vector<unsigned char>& in = inputs[k];
        for (size_t npieces : {size_t(1), size_t(3)}) {
            std::vector<unsigned char> z = {0x78, 0x01};
            for (size_t p = 0; p < npieces; ++p) {
                const size_t b = in.size() * p / npieces, e = in.size() * (p + 1) / npieces;
                std::vector<unsigned char> piece;
                deflate_literals(in.data() + b, e - b, p + 1 == npieces, piece);
                if (p + 1 < npieces) {
                    ASSERT_GE(piece.size(), 4u);
                    EXPECT_EQ(std::vector<unsigned char>(piece.end() - 4, piece.end()),
                              (std::vector<unsigned char>{0, 0, 0xff, 0xff}));
                }
                z.insert(z.end(), piece.begin(), piece.end());
            }
            const uLong adler = adler32(1L, in.data(), uInt(in.size()));
            for (int sh = 24; sh >= 0; sh -= 8)
                z.push_back((unsigned char)(adler >> sh));
            std::vector<unsigned char> out(in.size() + 1);
            uLongf n = uLongf(out.size());
            ASSERT_EQ(uncompress(out.data(), &n, z.data(), uLong(z.size())), Z_OK)
                << "input " << k << ", " << npieces << " pieces";
            out.resize(n);
            EXPECT_EQ(out, in) << "input " << k << ", " << npieces << " pieces";
        }
    }
    std::vector<unsigned char> rows(size_t(6) << 20);
    std::normal_distribution<double> g(0, 6);
    for (auto& c : rows)
        c = (unsigned char)(int(std::lround(g(rng))));
    std::vector<unsigned char> ours;
    deflate_literals(rows.data(), rows.size(), true, ours);
    z_stream zs{};
    ASSERT_EQ(deflateInit2(&zs, 1, Z_DEFLATED, -15, 8, Z_HUFFMAN_ONLY), Z_OK);
    std::vector<unsigned char> theirs(deflateBound(&zs, uLong(rows.size())));
    zs.next_in = rows.data();
    zs.avail_in = uInt(rows.size());
    zs.next_out = theirs.data();
    zs.avail_out = uInt(theirs.size());
    ASSERT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
    const size_t zlib_size = zs.total_out;
    deflateEnd(&zs);
    EXPECT_LE(double(ours.size()), 1.005 * double(zlib_size)) << ours.size() << " against " << zlib_size;
}

// The stream written straight into a descriptor (lib/exr_pipe.cpp) is, byte
// for byte, the file encode_image() makes in memory: for shapes from one
// pixel to one row of 2048, float and half, one to eight channels with
// layer names, data windows off the origin and inside a larger display
// window, and metadata; and for the cases it leaves to the buffered path
// (decreasing y, compression, another format).
TEST(Stream, WrittenStraightIntoThePipeIsTheEncodedFile)
{
    struct Case {
        int w, h, nch, x, y;
        const char* type;
        const char* compression;
        const char* order;
    };
    const Case cases[] = {
        {1, 1, 3, 0, 0, "float", "", ""},        {37, 11, 3, 0, 0, "float", "", ""},
        {37, 11, 4, -5, 3, "half", "", ""},      {2048, 1, 1, 0, 0, "float", "", ""},
        {3, 700, 8, 10, -20, "float", "", ""},   {64, 33, 3, 0, 0, "float", "", "decreasingY"},
        {64, 33, 3, 0, 0, "float", "zip", ""},   {64, 33, 3, 0, 0, "half", "piz", ""},
    };
    for (const Case& k : cases) {
        SCOPED_TRACE(std::to_string(k.w) + "x" + std::to_string(k.h) + "x" + std::to_string(k.nch) + " "
                     + k.type + " " + k.compression + " " + k.order);
        OIIO::ImageSpec spec(k.w, k.h, k.nch, OIIO::TypeFloat);
        spec.x = k.x;
        spec.y = k.y;
        spec.full_width = k.w + 9;
        spec.full_height = k.h + 4;
        if (k.nch == 8)
            spec.channelnames = {"R", "G", "B", "A", "Z", "diffuse.R", "diffuse.G", "diffuse.B"};
        spec.attribute("Software", "test");
        // OIIO's EXR writer stamps a frame without a DateTime with the time
        // of the write (capDate), so two writes a second apart differed; a
        // tool's frames carry their input's.
        spec.attribute("DateTime", "2026:01:01 00:00:00");
        spec.attribute("hdrfilm:frame", 7);
        if (*k.order)
            spec.attribute("openexr:lineOrder", k.order);
        ImageBuf img(spec);
        std::vector<float> v(size_t(k.w) * k.h * k.nch);
        for (size_t i = 0; i < v.size(); ++i)
            v[i] = float(i % 977) * 0.37f - 11.0f;
        img.set_pixels(img.roi(), OIIO::TypeFloat, v.data());
        WriteOptions wo;
        int bits = 0;
        ASSERT_TRUE(parse_data_type(k.type, wo.dtype, bits));
        wo.compression = k.compression;
        std::vector<unsigned char> want;
        std::string err;
        ASSERT_TRUE(encode_image(img, wo, want, err)) << err;
        const std::string path = temp_dir() + "/straight.exr";
        const int fd = ::open(path.c_str(), O_CREAT | O_TRUNC | O_WRONLY, 0644);
        ASSERT_GE(fd, 0);
        ASSERT_TRUE(write_to_fd(img, fd, wo, err)) << err;
        ::close(fd);
        const std::vector<unsigned char> got = slurp(path);
        ASSERT_EQ(got.size(), want.size());
        EXPECT_TRUE(got == want);
    }
    // A closed reading end: the one-line error, as from the buffered path.
    std::signal(SIGPIPE, SIG_IGN);  // as the tools do (Tool)
    int p[2];
    ASSERT_EQ(pipe(p), 0);
    ::close(p[0]);
    std::string err;
    EXPECT_FALSE(write_to_fd(test_pattern(16), p[1], {}, err));
    EXPECT_EQ(err, "broken pipe (the reading end was closed)");
    ::close(p[1]);
}
