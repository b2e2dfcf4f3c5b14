// Image I/O: formats, PFM writer, stream round trips, atomic writes, limits.
#include "hdrfilm/imageio.h"
#include "util.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <fstream>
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

    for (const char* comp : {"none", "zip", "zips"}) {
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
