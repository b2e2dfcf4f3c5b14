// Frames of a multi-frame stream: OpenEXR (every compression, scanline,
// tiled, MIP- and RIP-mapped) and PFM frames through a pipe that delivers
// them in odd pieces; errors; memory; hostile input.
#include "hdrfilm/framestream.h"
#include "hdrfilm/imageio.h"
#include "util.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <OpenEXR/openexr.h>  // types only: the library is reached through dlopen

#include <array>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <dlfcn.h>
#include <fcntl.h>
#include <fstream>
#include <pthread.h>
#include <random>
#include <thread>
#include <unistd.h>

using namespace hdrfilm;
using namespace hdrfilm_test;
using OIIO::ImageBuf;
using OIIO::ImageSpec;
using OIIO::TypeDesc;
using Bytes = std::vector<unsigned char>;

namespace {

const char* kCompressions[] = {"none", "rle",  "zips", "zip",  "piz",
                               "pxr24", "b44", "b44a", "dwaa", "dwab"};

bool lossless(const std::string& c)
{
    return c == "none" || c == "rle" || c == "zips" || c == "zip" || c == "piz";
}

std::string temp_dir()
{
    static std::string dir = [] {
        char tmpl[] = "/tmp/hdrfilm-frames-XXXXXX";
        return std::string(mkdtemp(tmpl));
    }();
    return dir;
}

Bytes slurp(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(f), {});
}

void spit(const std::string& path, const Bytes& b)
{
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()),
                                                std::streamsize(b.size()));
}

Bytes cat(std::initializer_list<const Bytes*> parts)
{
    Bytes all;
    for (const Bytes* p : parts)
        all.insert(all.end(), p->begin(), p->end());
    return all;
}

ImageBuf test_image(int w, int h, int nch, int seed = 0)
{
    return make_image(w, h, nch, [seed](int x, int y, int c) {
        return hash01(x + 31 * seed, y, c) * 8.0f - 1.0f;
    });
}

struct ExrOptions {
    std::string compression = "none";
    int tile = 0;              // tile width and height; 0 = scanline
    int tile_h = 0;            // 0 = as tile
    bool mipmap = false;
    bool round_up = false;     // level rounding for MIP-maps
    TypeDesc type = OIIO::TypeFloat;
    std::string line_order;    // "" or "decreasingY", "randomY"
    int x = 0, y = 0;          // data window origin
};

int level_dim(int size, int l, bool up)
{
    int s = size >> l;
    if (up && (s << l) < size)
        ++s;
    return std::max(s, 1);
}

// An OpenEXR file written by OIIO.
Bytes write_exr(const ImageBuf& img, const ExrOptions& o)
{
    static int serial = 0;
    const std::string path = temp_dir() + "/w" + std::to_string(serial++) + ".exr";
    ImageSpec spec = img.spec();
    spec.set_format(o.type);
    spec.x = spec.full_x = o.x;
    spec.y = spec.full_y = o.y;
    spec.attribute("compression", o.compression);
    if (!o.line_order.empty())
        spec.attribute("openexr:lineOrder", o.line_order);
    if (o.tile) {
        spec.tile_width = o.tile;
        spec.tile_height = o.tile_h ? o.tile_h : o.tile;
    }
    if (o.mipmap) {
        spec.attribute("textureformat", "Plain Texture");
        spec.attribute("openexr:roundingmode", o.round_up ? 1 : 0);
    }
    auto out = OIIO::ImageOutput::create("exr");
    EXPECT_TRUE(out);
    if (!out)
        return {};
    EXPECT_TRUE(out->open(path, spec, OIIO::ImageOutput::Create)) << out->geterror();
    EXPECT_TRUE(out->write_image(OIIO::TypeFloat, img.localpixels())) << out->geterror();
    if (o.mipmap) {
        const int w = spec.width, h = spec.height;
        for (int l = 1; level_dim(w, l - 1, o.round_up) > 1 || level_dim(h, l - 1, o.round_up) > 1;
             ++l) {
            ImageSpec ls = spec;
            ls.width = ls.full_width = level_dim(w, l, o.round_up);
            ls.height = ls.full_height = level_dim(h, l, o.round_up);
            ImageBuf level = test_image(ls.width, ls.height, spec.nchannels, l);
            EXPECT_TRUE(out->open(path, ls, OIIO::ImageOutput::AppendMIPLevel)) << out->geterror();
            EXPECT_TRUE(out->write_image(OIIO::TypeFloat, level.localpixels())) << out->geterror();
        }
    }
    EXPECT_TRUE(out->close()) << out->geterror();
    out.reset();  // OpenEXR completes a MIP-mapped file's offset table only here
    return slurp(path);
}

// A PFM file by hand: `header` then the pixels, bottom row first.
Bytes write_pfm(const ImageBuf& img, const std::string& header)
{
    Bytes b(header.begin(), header.end());
    const int w = img.spec().width, h = img.spec().height, nch = img.nchannels();
    for (int y = h - 1; y >= 0; --y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < nch; ++c) {
                float v = px(img, x, y, c);
                unsigned char raw[4];
                memcpy(raw, &v, 4);
                b.insert(b.end(), raw, raw + 4);
            }
    return b;
}

// ---------------------------------------------------------------- a hand-made RIP-map

void put32(Bytes& b, uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        b.push_back(static_cast<unsigned char>(v >> (8 * i)));
}
void put64(Bytes& b, uint64_t v)
{
    put32(b, uint32_t(v));
    put32(b, uint32_t(v >> 32));
}
void put_attr(Bytes& b, const std::string& name, const std::string& type, const Bytes& value)
{
    b.insert(b.end(), name.begin(), name.end());
    b.push_back(0);
    b.insert(b.end(), type.begin(), type.end());
    b.push_back(0);
    put32(b, uint32_t(value.size()));
    b.insert(b.end(), value.begin(), value.end());
}
Bytes le32s(std::initializer_list<uint32_t> v)
{
    Bytes b;
    for (uint32_t x : v)
        put32(b, x);
    return b;
}
uint32_t fbits(float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    return u;
}

// An uncompressed tiled one-channel ("Y", float) RIP-mapped OpenEXR file, as
// OpenEXR lays it out; `chunks` receives its tile count.  Level 0 holds
// `img`; the other levels hold their level numbers.
Bytes write_ripmap(const ImageBuf& img, int tw, int th, bool round_up, int& chunks)
{
    const int w = img.spec().width, h = img.spec().height;
    Bytes b = {0x76, 0x2f, 0x31, 0x01};
    put32(b, 2 | 0x200);
    Bytes ch = {'Y', 0};
    for (uint32_t v : {2u, 0u, 1u, 1u})  // FLOAT; pLinear + reserved; sampling
        put32(ch, v);
    ch.push_back(0);
    put_attr(b, "channels", "chlist", ch);
    put_attr(b, "compression", "compression", {0});
    put_attr(b, "dataWindow", "box2i", le32s({0, 0, uint32_t(w - 1), uint32_t(h - 1)}));
    put_attr(b, "displayWindow", "box2i", le32s({0, 0, uint32_t(w - 1), uint32_t(h - 1)}));
    put_attr(b, "lineOrder", "lineOrder", {0});
    put_attr(b, "pixelAspectRatio", "float", le32s({fbits(1.0f)}));
    put_attr(b, "screenWindowCenter", "v2f", le32s({0, 0}));
    put_attr(b, "screenWindowWidth", "float", le32s({fbits(1.0f)}));
    Bytes tiles = le32s({uint32_t(tw), uint32_t(th)});
    tiles.push_back(static_cast<unsigned char>(2 | (round_up ? 0x10 : 0)));
    put_attr(b, "tiles", "tiledesc", tiles);
    b.push_back(0);

    auto log2r = [&](int x) {
        int f = 0;
        while ((x >> f) > 1)
            ++f;
        return (round_up && (1 << f) < x) ? f + 1 : f;
    };
    const int nx = log2r(w) + 1, ny = log2r(h) + 1;
    struct Tile {
        int dx, dy, lx, ly, cw, chh;
    };
    std::vector<Tile> order;  // OpenEXR's table order: levels, then rows of tiles
    for (int ly = 0; ly < ny; ++ly)
        for (int lx = 0; lx < nx; ++lx) {
            const int lw = level_dim(w, lx, round_up), lh = level_dim(h, ly, round_up);
            for (int dy = 0; dy * th < lh; ++dy)
                for (int dx = 0; dx * tw < lw; ++dx)
                    order.push_back({dx, dy, lx, ly, std::min(tw, lw - dx * tw),
                                     std::min(th, lh - dy * th)});
        }
    chunks = int(order.size());
    uint64_t at = b.size() + 8 * order.size();
    for (const Tile& t : order) {
        put64(b, at);
        at += 20 + uint64_t(t.cw) * t.chh * 4;
    }
    for (const Tile& t : order) {
        for (int v : {t.dx, t.dy, t.lx, t.ly, t.cw * t.chh * 4})
            put32(b, uint32_t(v));
        for (int y = 0; y < t.chh; ++y)
            for (int x = 0; x < t.cw; ++x) {
                const float v = (t.lx == 0 && t.ly == 0)
                                    ? px(img, t.dx * tw + x, t.dy * th + y, 0)
                                    : float(t.lx * 100 + t.ly);
                put32(b, fbits(v));
            }
    }
    return b;
}

// OpenEXR's own count of a file's chunks (its core library, reached
// through dlopen as the tests link only OIIO), or -1 if unavailable.
int openexr_chunk_count(const Bytes& file)
{
    static void* lib = dlopen("libOpenEXRCore-3_1.so.30", RTLD_NOW);
    if (!lib)
        return -1;
    using start_fn = exr_result_t (*)(exr_context_t*, const char*,
                                      const exr_context_initializer_t*);
    using count_fn = exr_result_t (*)(exr_const_context_t, int, int32_t*);
    using finish_fn = exr_result_t (*)(exr_context_t*);
    auto start = reinterpret_cast<start_fn>(dlsym(lib, "exr_start_read"));
    auto count = reinterpret_cast<count_fn>(dlsym(lib, "exr_get_chunk_count"));
    auto finish = reinterpret_cast<finish_fn>(dlsym(lib, "exr_finish"));
    if (!start || !count || !finish)
        return -1;
    const std::string path = temp_dir() + "/count.exr";
    spit(path, file);
    exr_context_t ctx = nullptr;
    if (start(&ctx, path.c_str(), nullptr) != EXR_ERR_SUCCESS)
        return -2;
    int32_t n = -3;
    if (count(ctx, 0, &n) != EXR_ERR_SUCCESS)
        n = -3;
    finish(&ctx);
    return n;
}

// ---------------------------------------------------------------- the pipe

// A pipe whose writing end a thread feeds with `data` in pieces of the
// given sizes, in turn, then closes.
class Feeder {
public:
    explicit Feeder(Bytes data, std::vector<size_t> pieces = {1, 3, 7, 61, 509, 4099, 65537, 13},
                    int delay_us = 0)
        : m_data(std::move(data))
    {
        signal(SIGPIPE, SIG_IGN);
        int fds[2];
        EXPECT_EQ(pipe(fds), 0);
        m_read = fds[0];
        const int wfd = fds[1];
        m_thread = std::thread([this, wfd, pieces, delay_us] {
            size_t at = 0, k = 0;
            std::string err;
            while (at < m_data.size()) {
                const size_t n = std::min(pieces[k++ % pieces.size()], m_data.size() - at);
                if (!write_all(wfd, m_data.data() + at, n, err))
                    break;  // the reader stopped early
                at += n;
                if (delay_us)
                    std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
            }
            close(wfd);
        });
    }
    ~Feeder()
    {
        close(m_read);
        m_thread.join();
    }
    int fd() const { return m_read; }

private:
    Bytes m_data;
    int m_read = -1;
    std::thread m_thread;
};

struct Result {
    std::vector<FrameBytes> frames;
    int last = 99;  // what the final next() returned
    std::string err;
};

Result read_stream(int fd, const std::string& prefix = {}, const ReadOptions& opt = {})
{
    Result r;
    FrameReader reader(fd, prefix, opt);
    for (int guard = 0; guard < 100000; ++guard) {
        FrameBytes f;
        r.last = reader.next(f, r.err);
        if (r.last != 1)
            break;
        if (f.format == "openexr" || f.format == "pfm") {  // the others are read to the end
            EXPECT_LE(f.bytes.capacity(), f.bytes.size()) << "frame " << f.index;
        }
        r.frames.push_back(std::move(f));
    }
    return r;
}

Result read_piped(const Bytes& stream, const ReadOptions& opt = {})
{
    Feeder feed(stream);
    return read_stream(feed.fd(), {}, opt);
}

// Small streams (below the pipe's 64 KiB) go in at once, with no thread.
Result read_small(const Bytes& stream, const ReadOptions& opt = {})
{
    signal(SIGPIPE, SIG_IGN);
    int fds[2];
    EXPECT_EQ(pipe(fds), 0);
    EXPECT_LE(stream.size(), size_t(65536));
    std::string err;
    EXPECT_TRUE(write_all(fds[1], stream.data(), stream.size(), err)) << err;
    close(fds[1]);
    Result r = read_stream(fds[0], {}, opt);
    close(fds[0]);
    return r;
}

void expect_frames(const Result& r, const std::vector<const Bytes*>& files,
                   const std::vector<std::string>& formats = {})
{
    EXPECT_EQ(r.last, 0) << r.err;
    ASSERT_EQ(r.frames.size(), files.size());
    int64_t offset = 0;
    for (size_t i = 0; i < files.size(); ++i) {
        const FrameBytes& f = r.frames[i];
        EXPECT_EQ(f.index, int(i) + 1);
        EXPECT_EQ(f.offset, offset) << "frame " << i + 1;
        EXPECT_EQ(f.format, formats.empty() ? "openexr" : formats[i]) << "frame " << i + 1;
        EXPECT_TRUE(f.bytes == *files[i]) << "frame " << i + 1 << ": " << f.bytes.size()
                                          << " bytes, expected " << files[i]->size();
        offset += int64_t(files[i]->size());
    }
}

// The files one after another (a stream), and pointers to them, as
// expect_frames takes them.
Bytes concat(const std::vector<Bytes>& files, std::vector<const Bytes*>& ptrs)
{
    Bytes stream;
    for (const Bytes& f : files) {
        stream.insert(stream.end(), f.begin(), f.end());
        ptrs.push_back(&f);
    }
    return stream;
}

ImageBuf decode(const Bytes& bytes)
{
    ImageBuf img;
    std::string err;
    EXPECT_TRUE(read_image_from_memory(bytes, img, err)) << err;
    return img;
}

// The pixels OIIO's own reader gives for a file.
ImageBuf decode_with_oiio(const Bytes& bytes)
{
    static int serial = 0;  // a new name each time: ImageBuf caches by name
    const std::string path = temp_dir() + "/ref" + std::to_string(serial++) + ".exr";
    spit(path, bytes);
    ImageBuf img(path);
    EXPECT_TRUE(img.read(0, 0, true, OIIO::TypeFloat)) << img.geterror();
    return img;
}

}  // namespace

// ---------------------------------------------------------------- OpenEXR frames

TEST(FrameStream, EveryCompressionScanline)
{
    std::vector<Bytes> files;
    std::vector<ImageBuf> images;
    int seed = 0;
    for (const char* c : kCompressions) {
        // Sizes that are not multiples of any chunk height; 100 lines is
        // several chunks of 32, and 300 more than one dwab chunk.
        for (int h : {37, 300}) {
            images.push_back(test_image(29, h, 3, seed++));
            ExrOptions o;
            o.compression = c;
            files.push_back(write_exr(images.back(), o));
        }
        // Half channels (what b44 and dwa really compress) and four
        // channels, with a data window away from the origin.
        images.push_back(test_image(40, 70, 4, seed++));
        ExrOptions o;
        o.compression = c;
        o.type = OIIO::TypeHalf;
        o.x = -5;
        o.y = 11;
        files.push_back(write_exr(images.back(), o));
    }
    std::vector<const Bytes*> ptrs;
    Bytes stream = concat(files, ptrs);
    Result r = read_piped(stream);
    expect_frames(r, ptrs);
    ASSERT_EQ(r.frames.size(), files.size());
    for (size_t i = 0; i < files.size(); ++i) {
        const std::string comp = kCompressions[i / 3];
        ImageBuf got = decode(r.frames[i].bytes);
        if (lossless(comp) && images[i].spec().width == 29)  // float: exact
            expect_same_pixels(got, images[i]);
        else
            expect_same_pixels(got, decode_with_oiio(files[i]));
    }
}

TEST(FrameStream, EveryCompressionTiled)
{
    std::vector<Bytes> files;
    std::vector<ImageBuf> images;
    for (const char* c : kCompressions) {
        images.push_back(test_image(45, 33, 3, int(files.size())));
        ExrOptions o;
        o.compression = c;
        o.tile = 16;
        o.tile_h = 8;
        files.push_back(write_exr(images.back(), o));
    }
    std::vector<const Bytes*> ptrs;
    Bytes stream = concat(files, ptrs);
    Result r = read_piped(stream);
    expect_frames(r, ptrs);
    for (size_t i = 0; i < r.frames.size(); ++i) {
        ImageBuf got = decode(r.frames[i].bytes);
        if (lossless(kCompressions[i]))
            expect_same_pixels(got, images[i]);
        else
            expect_same_pixels(got, decode_with_oiio(files[i]));
    }
}

TEST(FrameStream, MipMappedTiled)
{
    std::vector<Bytes> files;
    std::vector<ImageBuf> images;
    for (const char* c : {"none", "zip", "piz", "dwab"})
        for (bool up : {false, true}) {
            images.push_back(test_image(37, 23, 3, int(files.size())));
            ExrOptions o;
            o.compression = c;
            o.tile = 8;
            o.mipmap = true;
            o.round_up = up;
            files.push_back(write_exr(images.back(), o));
        }
    // Each really has its levels.
    for (const Bytes& f : files) {
        const std::string path = temp_dir() + "/mip.exr";
        spit(path, f);
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in);
        int levels = 0;
        while (in->seek_subimage(0, levels))
            ++levels;
        EXPECT_GE(levels, 6);
    }
    std::vector<const Bytes*> ptrs;
    Bytes stream = concat(files, ptrs);
    Result r = read_piped(stream);
    expect_frames(r, ptrs);
    for (size_t i = 0; i < r.frames.size(); ++i) {
        ImageBuf got = decode(r.frames[i].bytes);
        if (i / 2 < 2)  // none, zip
            expect_same_pixels(got, images[i]);
    }
}

TEST(FrameStream, RipMappedTiled)
{
    std::vector<Bytes> files;
    std::vector<ImageBuf> images;
    for (bool up : {false, true})
        for (auto [w, h, tw, th] : {std::array<int, 4>{37, 23, 8, 4},
                                    std::array<int, 4>{64, 17, 16, 16},
                                    std::array<int, 4>{1, 9, 2, 3}}) {
            images.push_back(make_image(w, h, 1, [](int x, int y, int) {
                return float(x) + 0.25f * float(y);
            }));
            int chunks = 0;
            files.push_back(write_ripmap(images.back(), tw, th, up, chunks));
            // OpenEXR agrees on the layout these tests and the reader assume.
            EXPECT_EQ(openexr_chunk_count(files.back()), chunks)
                << w << "x" << h << " up=" << up << " (-1: OpenEXR's core library not found)";
        }
    std::vector<const Bytes*> ptrs;
    Bytes stream = concat(files, ptrs);
    Result r = read_piped(stream);
    expect_frames(r, ptrs);
    for (size_t i = 0; i < r.frames.size(); ++i)
        expect_same_pixels(decode(r.frames[i].bytes), images[i]);
}

TEST(FrameStream, ChunksOutOfOrder)
{
    // Decreasing lines: the chunks lie in the file in the reverse order of
    // the offset table.
    ImageBuf a = test_image(20, 50, 3, 1), b = test_image(33, 41, 3, 2);
    ExrOptions o;
    o.line_order = "decreasingY";
    o.compression = "zip";
    const Bytes fa = write_exr(a, o);
    o.compression = "none";
    const Bytes fb = write_exr(b, o);
    o.tile = 8;
    o.line_order = "randomY";
    const Bytes fc = write_exr(a, o);
    Result r = read_piped(cat({&fa, &fb, &fc}));
    expect_frames(r, {&fa, &fb, &fc});
    ASSERT_EQ(r.frames.size(), 3u);
    expect_same_pixels(decode(r.frames[0].bytes), a);
    expect_same_pixels(decode(r.frames[1].bytes), b);
    expect_same_pixels(decode(r.frames[2].bytes), a);
}

TEST(FrameStream, ToolStreamFrames)
{
    // What the tools write to standard output (encode_image).
    std::vector<Bytes> files(5);
    std::vector<ImageBuf> images;
    std::vector<const Bytes*> ptrs;
    std::string err;
    for (int i = 0; i < 5; ++i) {
        images.push_back(test_image(16 + i, 9 + 2 * i, 3, i));
        ASSERT_TRUE(encode_image(images.back(), {}, files[i], err)) << err;
        ptrs.push_back(&files[i]);
    }
    Bytes stream;
    for (const Bytes& f : files)
        stream.insert(stream.end(), f.begin(), f.end());
    Result r = read_piped(stream);
    expect_frames(r, ptrs);
    for (size_t i = 0; i < r.frames.size(); ++i)
        expect_same_pixels(decode(r.frames[i].bytes), images[i]);
}

// ---------------------------------------------------------------- PFM frames

TEST(FrameStream, PfmFrames)
{
    ImageBuf rgb = test_image(4, 3, 3, 1), grey = test_image(5, 2, 1, 2);
    const Bytes p1 = write_pfm(rgb, "PF\n4 3\n-1\n");
    const Bytes p2 = write_pfm(grey, "Pf\n5 2\n-1.0\n");
    const Bytes p3 = write_pfm(rgb, "PF # a comment\n# another\n4\t3 -1.000\r");
    Bytes p4;
    std::string err;
    ASSERT_TRUE(encode_pfm(grey, p4, err)) << err;
    Result r = read_piped(cat({&p1, &p2, &p3, &p4}));
    expect_frames(r, {&p1, &p2, &p3, &p4}, {"pfm", "pfm", "pfm", "pfm"});
    ASSERT_EQ(r.frames.size(), 4u);
    // OIIO reads the same bytes as one frame's pixels (its header rules and
    // ours agree).
    expect_same_pixels(decode(r.frames[0].bytes), rgb);
    expect_same_pixels(decode(r.frames[1].bytes), grey);
    expect_same_pixels(decode(r.frames[2].bytes), rgb);
    expect_same_pixels(decode(r.frames[3].bytes), grey);
}

TEST(FrameStream, MixedExrAndPfm)
{
    ImageBuf a = test_image(30, 20, 3, 1), b = test_image(7, 5, 3, 2);
    ExrOptions o;
    o.compression = "piz";
    const Bytes e1 = write_exr(a, o);
    const Bytes f1 = write_pfm(b, "PF\n7 5\n-1\n");
    o.tile = 16;
    o.compression = "none";
    const Bytes e2 = write_exr(b, o);
    const Bytes f2 = write_pfm(a, "PF\n30 20\n-1\n");
    Result r = read_piped(cat({&f1, &e1, &f1, &e2, &f2, &e1}));
    expect_frames(r, {&f1, &e1, &f1, &e2, &f2, &e1},
                  {"pfm", "openexr", "pfm", "openexr", "pfm", "openexr"});
    ASSERT_EQ(r.frames.size(), 6u);
    expect_same_pixels(decode(r.frames[3].bytes), b);
    expect_same_pixels(decode(r.frames[4].bytes), a);
}

// ---------------------------------------------------------------- ends and errors

TEST(FrameStream, EmptyInputEndsAtOnce)
{
    Result r = read_small({});
    EXPECT_EQ(r.last, 0);
    EXPECT_TRUE(r.frames.empty());
    // and says so again
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    close(fds[1]);
    FrameReader reader(fds[0]);
    FrameBytes f;
    std::string err;
    EXPECT_EQ(reader.next(f, err), 0);
    EXPECT_EQ(reader.next(f, err), 0);
    EXPECT_EQ(reader.frames_read(), 0);
    close(fds[0]);
}

TEST(FrameStream, OtherFormatIsTheWholeInput)
{
    ImageBuf img = test_image(40, 30, 3, 3);
    for (const char* format : {"png", "tiff", "hdr"}) {
        Bytes file;
        std::string err;
        WriteOptions wo;
        wo.format = format;
        ASSERT_TRUE(encode_image(img, wo, file, err)) << err;
        Result r = read_piped(file);
        expect_frames(r, {&file}, {format});
        ASSERT_EQ(r.frames.size(), 1u);
        ImageBuf back = decode(r.frames[0].bytes);
        EXPECT_EQ(back.spec().width, 40);
    }
    // Whatever follows belongs to it: the whole rest of the input (TIFF's
    // end is nowhere in its header).
    Bytes tiff, png;
    std::string err;
    WriteOptions wo;
    wo.format = "tiff";
    ASSERT_TRUE(encode_image(img, wo, tiff, err)) << err;
    Bytes twice = cat({&tiff, &tiff});
    Result r = read_piped(twice);
    expect_frames(r, {&twice}, {"tiff"});
    // A PNG ends at its IEND chunk: what follows is an error, not dropped.
    wo.format = "png";
    ASSERT_TRUE(encode_image(img, wo, png, err)) << err;
    r = read_piped(cat({&png, &png}));
    EXPECT_NE(r.err.find("several PNG images (the second at byte " + std::to_string(png.size()) + ")"),
              std::string::npos) << r.err;
    Bytes tail = png;
    tail.push_back('x');
    r = read_piped(tail);
    EXPECT_NE(r.err.find("1 byte after the PNG image's end (byte " + std::to_string(png.size()) + ")"), std::string::npos) << r.err;
}

TEST(FrameStream, OtherFormatAfterFramesIsAnError)
{
    ImageBuf img = test_image(8, 8, 3);
    Bytes exr, png;
    std::string err;
    ASSERT_TRUE(encode_image(img, {}, exr, err));
    WriteOptions wo;
    wo.format = "png";
    ASSERT_TRUE(encode_image(img, wo, png, err));
    Result r = read_small(cat({&exr, &png}));
    EXPECT_EQ(r.last, -1);
    ASSERT_EQ(r.frames.size(), 1u);
    EXPECT_EQ(r.err, "frame 2 (byte " + std::to_string(exr.size())
                         + "): a png file after other frames (only OpenEXR and PFM frames can "
                           "be concatenated)");
}

TEST(FrameStream, TruncatedSecondFrame)
{
    ImageBuf a = test_image(64, 64, 3, 1);
    ExrOptions o;
    const Bytes f1 = write_exr(a, o);  // 64 chunks of one line
    Bytes f2 = f1;
    const std::string at = "frame 2 (byte " + std::to_string(f1.size()) + "): ";

    // In the middle of the pixels: chunk 17 of 64 holds the 17th line.
    const size_t line = 64 * 3 * 4 + 8;
    const size_t table_end = f1.size() - 64 * line;
    f2.resize(table_end + 16 * line + 100);
    Result r = read_piped(cat({&f1, &f2}));
    EXPECT_EQ(r.last, -1);
    ASSERT_EQ(r.frames.size(), 1u);
    EXPECT_TRUE(r.frames[0].bytes == f1);
    EXPECT_EQ(r.err, at + "truncated OpenEXR file (ends in chunk 17 of 64)");

    // Just before a chunk's header ends, and in the last chunk.
    f2.resize(table_end + 16 * line + 5);
    EXPECT_EQ(read_piped(cat({&f1, &f2})).err, at + "truncated OpenEXR file (ends in chunk 17 of 64)");
    f2 = f1;
    f2.pop_back();
    EXPECT_EQ(read_piped(cat({&f1, &f2})).err, at + "truncated OpenEXR file (ends in chunk 64 of 64)");
    // In the offset table, the header, the magic number.
    f2.resize(table_end - 9);
    EXPECT_EQ(read_piped(cat({&f1, &f2})).err, at + "truncated OpenEXR file (ends in the offset table)");
    f2.resize(100);
    EXPECT_EQ(read_piped(cat({&f1, &f2})).err, at + "truncated OpenEXR file (ends in the header)");
    f2.resize(6);
    EXPECT_EQ(read_piped(cat({&f1, &f2})).err, at + "truncated OpenEXR file (ends in the header)");

    // A truncated PFM.
    Bytes p = write_pfm(test_image(4, 3, 3), "PF\n4 3\n-1\n");
    const size_t full = p.size();
    p.resize(p.size() - 10);
    r = read_small(cat({&f1, &p}));
    EXPECT_EQ(r.err, at + "truncated PFM file (" + std::to_string(full - 10) + " of "
                         + std::to_string(full) + " bytes)");
    p.resize(5);
    r = read_small(cat({&f1, &p}));
    EXPECT_EQ(r.err, at + "truncated PFM file (ends in the header)");
}

TEST(FrameStream, GarbageBetweenFrames)
{
    Bytes exr;
    std::string err;
    ASSERT_TRUE(encode_image(test_image(10, 10, 3), {}, exr, err));
    const std::string at = "frame 2 (byte " + std::to_string(exr.size()) + "): ";
    for (const std::string& junk :
         std::vector<std::string>{"garbage!", "\n", " ", std::string(1, '\0'), "v/1", "PF"}) {
        Bytes g(junk.begin(), junk.end());
        Result r = read_small(cat({&exr, &g, &exr}));
        EXPECT_EQ(r.last, -1) << junk;
        EXPECT_EQ(r.frames.size(), 1u);
        EXPECT_EQ(r.err, at + "not an OpenEXR or PFM frame (garbage between frames?)") << junk;
    }
    // Trailing bytes after the last frame are garbage too, not a clean end.
    Bytes nl = {'\n'};
    Result r = read_small(cat({&exr, &exr, &nl}));
    EXPECT_EQ(r.frames.size(), 2u);
    EXPECT_EQ(r.err, "frame 3 (byte " + std::to_string(2 * exr.size())
                         + "): not an OpenEXR or PFM frame (garbage between frames?)");
    // Garbage as the whole input.
    Bytes junk(100, 'x');
    r = read_small(junk);
    EXPECT_EQ(r.last, -1);
    EXPECT_NE(r.err.find("frame 1 (byte 0): not an image"), std::string::npos) << r.err;
}

TEST(FrameStream, ErrorsAreSticky)
{
    Bytes exr;
    std::string err;
    ASSERT_TRUE(encode_image(test_image(10, 10, 3), {}, exr, err));
    Bytes junk = {'x', 'y', 'z'};
    Bytes all = cat({&exr, &junk, &exr});
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    ASSERT_TRUE(write_all(fds[1], all.data(), all.size(), err));
    close(fds[1]);
    FrameReader reader(fds[0]);
    FrameBytes f;
    EXPECT_EQ(reader.next(f, err), 1);
    EXPECT_EQ(reader.next(f, err), -1);
    const std::string first = err;
    err.clear();
    EXPECT_EQ(reader.next(f, err), -1);
    EXPECT_EQ(err, first);
    close(fds[0]);
}

TEST(FrameStream, RefusesMultiPartAndDeep)
{
    const std::string path = temp_dir() + "/parts.exr";
    ImageSpec specs[2] = {ImageSpec(8, 8, 3, OIIO::TypeFloat), ImageSpec(8, 8, 1, OIIO::TypeFloat)};
    {
        auto out = OIIO::ImageOutput::create("exr");
        ASSERT_TRUE(out->open(path, 2, specs)) << out->geterror();
        ImageBuf a = test_image(8, 8, 3), b = test_image(8, 8, 1);
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, a.localpixels()));
        ASSERT_TRUE(out->open(path, specs[1], OIIO::ImageOutput::AppendSubimage));
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, b.localpixels()));
        ASSERT_TRUE(out->close());
    }
    Bytes parts = slurp(path);
    Result r = read_small(parts);
    EXPECT_EQ(r.last, -1);
    EXPECT_EQ(r.err, "frame 1 (byte 0): multi-part OpenEXR files are not supported (one part "
                     "per frame)");

    Bytes exr;
    std::string err;
    ASSERT_TRUE(encode_image(test_image(8, 8, 3), {}, exr, err));
    Bytes deep = exr;
    deep[5] |= 0x08;  // the non-image flag, 0x800
    r = read_small(cat({&exr, &deep}));
    EXPECT_EQ(r.err, "frame 2 (byte " + std::to_string(exr.size())
                         + "): deep OpenEXR files are not supported");
    Bytes v3 = exr;
    v3[4] = 3;
    EXPECT_EQ(read_small(v3).err, "frame 1 (byte 0): unsupported OpenEXR version 3");
    Bytes flags = exr;
    flags[6] = 0x01;
    EXPECT_NE(read_small(flags).err.find("unknown OpenEXR version flags"), std::string::npos);
}

// ---------------------------------------------------------------- reading

TEST(FrameStream, ReadsNoByteOfTheNextFrame)
{
    ImageBuf a = test_image(20, 40, 3, 1);
    ExrOptions o;
    o.compression = "zip";
    const Bytes e = write_exr(a, o);
    o.tile = 8;
    o.mipmap = true;
    const Bytes m = write_exr(a, o);
    const Bytes p = write_pfm(test_image(3, 2, 1), "Pf\n3 2\n-1\n");
    const Bytes tail = {'r', 'e', 's', 't'};
    for (const Bytes* first : {&e, &m, &p}) {
        Bytes all = cat({first, &tail});
        Feeder feed(all, {1});  // a byte at a time: read(2) returns all there is
        FrameReader reader(feed.fd());
        FrameBytes f;
        std::string err;
        ASSERT_EQ(reader.next(f, err), 1) << err;
        EXPECT_TRUE(f.bytes == *first);
        EXPECT_EQ(reader.position(), int64_t(first->size()));
        // The descriptor is just after the frame.
        Bytes rest;
        unsigned char c;
        while (read(feed.fd(), &c, 1) == 1)
            rest.push_back(c);
        EXPECT_TRUE(rest == tail);
    }
}

TEST(FrameStream, PrefixAlreadyRead)
{
    Bytes a, b;
    std::string err;
    ASSERT_TRUE(encode_image(test_image(5, 6, 3, 1), {}, a, err));
    ASSERT_TRUE(encode_image(test_image(7, 3, 3, 2), {}, b, err));
    for (size_t peeked : {size_t(0), size_t(1), size_t(4), size_t(8), size_t(300), a.size(),
                          a.size() + 9}) {
        Bytes all = cat({&a, &b});
        const std::string prefix(all.begin(), all.begin() + long(peeked));
        Bytes rest(all.begin() + long(peeked), all.end());
        Feeder feed(rest);
        Result r = read_stream(feed.fd(), prefix);
        expect_frames(r, {&a, &b});
    }
    // The whole input in the prefix.
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    close(fds[1]);
    Bytes all = cat({&a, &b});
    Result r = read_stream(fds[0], std::string(all.begin(), all.end()));
    expect_frames(r, {&a, &b});
    close(fds[0]);
}

TEST(FrameStream, RegularFileAndNonBlockingPipe)
{
    Bytes a, b;
    std::string err;
    ASSERT_TRUE(encode_image(test_image(50, 60, 3, 1), {}, a, err));
    b = write_pfm(test_image(9, 9, 3), "PF\n9 9\n-1\n");
    Bytes all = cat({&a, &b, &a});
    const std::string path = temp_dir() + "/stream.bin";
    spit(path, all);
    int fd = open(path.c_str(), O_RDONLY);
    ASSERT_GE(fd, 0);
    expect_frames(read_stream(fd), {&a, &b, &a}, {"openexr", "pfm", "openexr"});
    close(fd);

    Feeder feed(all, {1000, 3}, 50);
    fcntl(feed.fd(), F_SETFL, fcntl(feed.fd(), F_GETFL) | O_NONBLOCK);
    expect_frames(read_stream(feed.fd()), {&a, &b, &a}, {"openexr", "pfm", "openexr"});
}

namespace {
std::atomic<int> g_signals{0};
void on_signal(int)
{
    g_signals.fetch_add(1);
}
}  // namespace

TEST(FrameStream, ReadsRetriedAfterSignals)
{
    // A handler without SA_RESTART: a blocked read(2) fails with EINTR.
    struct sigaction sa = {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    struct sigaction old;
    ASSERT_EQ(sigaction(SIGUSR1, &sa, &old), 0);

    Bytes a;
    std::string err;
    ASSERT_TRUE(encode_image(test_image(30, 30, 3, 1), {}, a, err));
    Bytes all = cat({&a, &a});
    Feeder feed(all, {777}, 2000);  // slow: the reader waits in read(2)
    std::atomic<bool> done{false};
    const pthread_t reader_thread = pthread_self();
    std::thread killer([&] {
        for (int i = 0; i < 5000 && !done; ++i) {
            pthread_kill(reader_thread, SIGUSR1);
            std::this_thread::sleep_for(std::chrono::microseconds(300));
        }
    });
    Result r = read_stream(feed.fd());
    done = true;
    killer.join();
    sigaction(SIGUSR1, &old, nullptr);
    expect_frames(r, {&a, &a});
    EXPECT_GT(g_signals.load(), 10);
}

// ---------------------------------------------------------------- memory

TEST(FrameStream, TwoHundredFramesHoldOneAtATime)
{
    // Frames of different sizes, compressions and layouts.
    std::vector<Bytes> kinds;
    ExrOptions o;
    kinds.push_back(write_exr(test_image(96, 64, 4, 1), o));
    o.compression = "zip";
    kinds.push_back(write_exr(test_image(40, 30, 3, 2), o));
    o.tile = 16;
    kinds.push_back(write_exr(test_image(128, 80, 3, 3), o));
    kinds.push_back(write_pfm(test_image(33, 21, 3, 4), "PF\n33 21\n-1\n"));
    o.compression = "none";
    o.mipmap = true;
    kinds.push_back(write_exr(test_image(70, 50, 3, 5), o));
    size_t largest = 0;
    for (const Bytes& k : kinds)
        largest = std::max(largest, k.size());

    Bytes stream;
    std::vector<const Bytes*> expect;
    for (int i = 0; i < 200; ++i) {
        const Bytes& k = kinds[(i * 7 + i / 5) % kinds.size()];
        stream.insert(stream.end(), k.begin(), k.end());
        expect.push_back(&k);
    }
    Feeder feed(stream);
    FrameReader reader(feed.fd());
    FrameBytes f;  // one buffer, reused
    std::string err;
    int64_t offset = 0;
    for (int i = 0; i < 200; ++i) {
        ASSERT_EQ(reader.next(f, err), 1) << err;
        EXPECT_EQ(f.index, i + 1);
        EXPECT_EQ(f.offset, offset);
        ASSERT_TRUE(f.bytes == *expect[i]) << "frame " << i + 1;
        EXPECT_LE(f.bytes.capacity(), largest) << "frame " << i + 1;
        EXPECT_LT(f.bytes.capacity(), 2 * largest);
        offset += int64_t(f.bytes.size());
        // Fresh buffers never get more than their frame.
        if (i % 10 == 0) {
            FrameBytes g;
            g.bytes.swap(f.bytes);
        }
    }
    EXPECT_EQ(reader.next(f, err), 0) << err;
}

TEST(FrameStream, LargeFrameCapacityIsItsSize)
{
    // A few MiB, arriving in pipe-sized pieces: growth is geometric but
    // stops at the size the offsets prove.
    ImageBuf big = test_image(700, 500, 4, 9);
    Bytes a, p;
    std::string err;
    ASSERT_TRUE(encode_image(big, {}, a, err));
    ExrOptions o;
    o.compression = "zip";
    o.tile = 64;
    const Bytes t = write_exr(big, o);
    ASSERT_TRUE(encode_pfm(big, p, err));
    Feeder feed(cat({&a, &t, &p}), {65536, 4096, 1});
    FrameReader reader(feed.fd());
    for (const Bytes* want : std::vector<const Bytes*>{&a, &t, &p}) {
        FrameBytes f;
        ASSERT_EQ(reader.next(f, err), 1) << err;
        EXPECT_TRUE(f.bytes == *want);
        EXPECT_EQ(f.bytes.capacity(), f.bytes.size());
    }
}

// ---------------------------------------------------------------- hostile input

namespace {

// A minimal scanline header with the given data window and compression;
// `extra` attributes go before the end of the header.
Bytes exr_header(int32_t xmax, int32_t ymax, int compression = 0, const Bytes& extra = {},
                 uint32_t flags = 0)
{
    Bytes b = {0x76, 0x2f, 0x31, 0x01};
    put32(b, 2 | flags);
    Bytes ch = {'R', 0};
    for (uint32_t v : {2u, 0u, 1u, 1u})
        put32(ch, v);
    ch.push_back(0);
    put_attr(b, "channels", "chlist", ch);
    put_attr(b, "compression", "compression", {static_cast<unsigned char>(compression)});
    put_attr(b, "dataWindow", "box2i", le32s({0, 0, uint32_t(xmax), uint32_t(ymax)}));
    put_attr(b, "displayWindow", "box2i", le32s({0, 0, uint32_t(xmax), uint32_t(ymax)}));
    put_attr(b, "lineOrder", "lineOrder", {0});
    put_attr(b, "pixelAspectRatio", "float", le32s({fbits(1.0f)}));
    put_attr(b, "screenWindowCenter", "v2f", le32s({0, 0}));
    put_attr(b, "screenWindowWidth", "float", le32s({fbits(1.0f)}));
    b.insert(b.end(), extra.begin(), extra.end());
    b.push_back(0);
    return b;
}

std::string first_error(const Bytes& stream, const ReadOptions& opt = {})
{
    Result r = read_small(stream, opt);
    EXPECT_EQ(r.last, -1);
    EXPECT_EQ(r.err.find('\n'), std::string::npos) << r.err;
    return r.err;
}

}  // namespace

TEST(FrameStream, HostileHeaders)
{
    // Valid as built: 2x3, one float channel, no compression.
    Bytes ok = exr_header(1, 2);
    const uint64_t table = ok.size() + 3 * 8;
    for (int y = 0; y < 3; ++y)
        put64(ok, table + uint64_t(y) * 16);
    for (int y = 0; y < 3; ++y) {
        put32(ok, uint32_t(y));
        put32(ok, 8);
        put32(ok, fbits(1.0f));
        put32(ok, fbits(2.0f));
    }
    Result r = read_small(ok);
    ASSERT_EQ(r.last, 0) << r.err;
    ASSERT_EQ(r.frames.size(), 1u);
    EXPECT_TRUE(r.frames[0].bytes == ok);
    expect_same_pixels(decode(ok), make_image(2, 3, 1, [](int x, int, int) {
                           return x ? 2.0f : 1.0f;
                       }));

    auto expect_error = [](const Bytes& b, const std::string& want, const ReadOptions& opt = {}) {
        const std::string e = first_error(b, opt);
        EXPECT_NE(e.find(want), std::string::npos) << e << "  (wanted: " << want << ")";
    };
    // More pixels than --max-pixels: refused from the header alone.
    expect_error(exr_header(65535, 65535), "more than --max-pixels");
    ReadOptions small;
    small.max_pixels = 5;
    expect_error(ok, "more than --max-pixels 5", small);
    expect_error(exr_header(-5, 2), "data window");
    expect_error(exr_header(1, 2, 12), "unknown OpenEXR compression 12");

    // A negative attribute size, and one past the header limit.
    Bytes neg = ok;
    neg[8 + 9 + 7] = 0xff, neg[8 + 9 + 7 + 3] = 0xff;  // channels' size field
    expect_error(neg, "negative size");
    Bytes huge = exr_header(1, 2);
    huge.resize(8);
    put_attr(huge, "comments", "string", {});
    huge.resize(huge.size() - 4);
    put32(huge, 20u << 20);
    expect_error(huge, "OpenEXR header over 16 MiB");
    Bytes longname = exr_header(1, 2, 0, [] {
        Bytes b;
        put_attr(b, std::string(300, 'n'), "int", le32s({1}));
        return b;
    }());
    expect_error(longname, "longer than 255 bytes");
    // Missing or malformed required attributes.
    Bytes nochan = {0x76, 0x2f, 0x31, 0x01};
    put32(nochan, 2);
    put_attr(nochan, "compression", "compression", {0});
    put_attr(nochan, "dataWindow", "box2i", le32s({0, 0, 1, 1}));
    nochan.push_back(0);
    nochan.resize(nochan.size() + 64);
    expect_error(nochan, "no 'channels' attribute");
    Bytes badwin = exr_header(1, 2, 0, [] {
        Bytes b;
        put_attr(b, "dataWindow", "box2i", le32s({0, 0, 1}));
        return b;
    }());
    expect_error(badwin, "bad 'dataWindow' attribute");
    Bytes tiled = exr_header(1, 2, 0, {}, 0x200);
    tiled.resize(tiled.size() + 64);
    expect_error(tiled, "no 'tiles' attribute");
    Bytes badcount = exr_header(1, 2, 0, [] {
        Bytes b;
        put_attr(b, "chunkCount", "int", le32s({1000}));
        return b;
    }());
    badcount.resize(badcount.size() + 64);
    expect_error(badcount, "chunkCount 1000");
    Bytes deeptype = exr_header(1, 2, 0, [] {
        Bytes b;
        put_attr(b, "type", "string", {'d', 'e', 'e', 'p', 't', 'i', 'l', 'e'});
        return b;
    }());
    expect_error(deeptype, "deep OpenEXR files are not supported");

    // Offsets before the table's end, far past the file, or overlapping.
    const size_t table_at = ok.size() - 3 * 8 - 3 * 16;
    auto with_offset = [&](int i, uint64_t v) {
        Bytes b = ok;
        for (int k = 0; k < 8; ++k)
            b[table_at + 8 * i + k] = static_cast<unsigned char>(v >> (8 * k));
        return b;
    };
    expect_error(with_offset(1, 0), "damaged OpenEXR offset table (chunk 2 at byte 0");
    expect_error(with_offset(2, table - 1), "before the table's end");
    expect_error(with_offset(2, uint64_t(1) << 40), "past any size the header allows");
    expect_error(with_offset(2, table), "overlaps");
    // Chunk sizes: negative, zero, beyond what a line could need; a line
    // outside the data window.
    auto with_chunk = [&](int chunk, int field, uint32_t v) {
        Bytes b = ok;
        const size_t at = table + 16 * size_t(chunk) + 4 * size_t(field);
        for (int k = 0; k < 4; ++k)
            b[at + k] = static_cast<unsigned char>(v >> (8 * k));
        return b;
    };
    expect_error(with_chunk(1, 1, 0xffffffffu), "chunk 2 of 3 claims -1 bytes");
    expect_error(with_chunk(1, 1, 0), "claims 0 bytes");
    expect_error(with_chunk(2, 1, 1u << 30), "claims 1073741824 bytes");
    expect_error(with_chunk(0, 0, 7), "is for line 7, outside the data window");
}

TEST(FrameStream, EveryTruncationIsReported)
{
    // Each prefix of a stream of three small frames: the whole frames in it
    // come out, then a clean end exactly at a frame boundary, else an error
    // naming the frame that is cut.
    ExrOptions o;
    o.compression = "zip";
    o.tile = 4;
    o.mipmap = true;
    const Bytes a = write_exr(test_image(9, 7, 3, 1), o);
    const Bytes b = write_pfm(test_image(3, 2, 3, 2), "PF\n3 2\n-1\n");
    Bytes c;
    std::string err;
    ASSERT_TRUE(encode_image(test_image(5, 4, 1, 3), {}, c, err));
    const Bytes all = cat({&a, &b, &c});
    const size_t ends[3] = {a.size(), a.size() + b.size(), all.size()};
    for (size_t n = 0; n <= all.size(); ++n) {
        Result r = read_small(Bytes(all.begin(), all.begin() + long(n)));
        size_t whole = 0;
        while (whole < 3 && ends[whole] <= n)
            ++whole;
        ASSERT_EQ(r.frames.size(), whole) << n;
        const bool boundary = n == 0 || (whole > 0 && ends[whole - 1] == n);
        if (boundary) {
            EXPECT_EQ(r.last, 0) << n << ": " << r.err;
        } else {
            EXPECT_EQ(r.last, -1) << n;
            const std::string at = "frame " + std::to_string(whole + 1) + " (byte "
                                   + std::to_string(whole ? ends[whole - 1] : 0) + "): ";
            EXPECT_EQ(r.err.compare(0, at.size(), at), 0) << n << ": " << r.err;
            // a frame cut short is called truncated (or, when too short to
            // recognise, unrecognised)
            EXPECT_TRUE(r.err.find("truncated") != std::string::npos
                        || r.err.find("not an") != std::string::npos)
                << n << ": " << r.err;
        }
    }
}

TEST(FrameStream, SurvivesCorruption)
{
    // Random bytes changed in a valid stream: any outcome but a crash, an
    // error of more than one line, or memory beyond what arrived.
    ExrOptions o;
    o.compression = "piz";
    const Bytes a = write_exr(test_image(12, 40, 3, 1), o);
    o.tile = 8;
    o.mipmap = true;
    o.compression = "zip";
    const Bytes b = write_exr(test_image(17, 9, 3, 2), o);
    const Bytes p = write_pfm(test_image(3, 3, 1, 3), "Pf\n3 3\n-1\n");
    const Bytes all = cat({&a, &b, &p});
    std::mt19937 rng(12345);
    for (int iter = 0; iter < 10000; ++iter) {
        Bytes s = all;
        const int edits = 1 + int(rng() % 4);
        for (int e = 0; e < edits; ++e) {
            // Mostly in headers, offset tables and chunk headers, where sizes
            // live; sometimes anywhere.
            const size_t frame_start = (rng() % 2) ? 0 : a.size();
            const size_t span = std::min<size_t>((rng() % 4) ? 800 : s.size(),
                                                 s.size() - frame_start);
            const size_t at = frame_start + rng() % span;
            switch (rng() % 3) {
            case 0: s[at] = static_cast<unsigned char>(rng()); break;
            case 1: s[at] ^= static_cast<unsigned char>(1u << (rng() % 8)); break;
            default: s[at] = (rng() % 2) ? 0xff : 0x00; break;
            }
        }
        if (rng() % 4 == 0)
            s.resize(rng() % s.size());
        Result r = read_small(s);
        EXPECT_TRUE(r.last == 0 || r.last == -1) << iter;
        if (r.last == -1) {
            EXPECT_EQ(r.err.compare(0, 6, "frame "), 0) << r.err;
            EXPECT_EQ(r.err.find('\n'), std::string::npos) << r.err;
        }
        size_t total = 0;
        for (const FrameBytes& f : r.frames)
            total += f.bytes.size();
        EXPECT_LE(total, s.size());
    }
}
