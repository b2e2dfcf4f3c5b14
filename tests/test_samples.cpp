// hdrfilter's sample stream: the header, text and binary records, errors,
// and telling a stream from an image.
#include "hdrfilm/film.h"
#include "hdrfilm/samples.h"
#include "film_util.h"
#include "util.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fcntl.h>
#include <random>
#include <thread>
#include <unistd.h>

using namespace hdrfilm;
using namespace hdrfilm_test;

namespace {


std::string temp_file(const std::string& content)
{
    char tmpl[] = "/tmp/hdrfilm-samples-XXXXXX";
    int fd = mkstemp(tmpl);
    EXPECT_EQ(write(fd, content.data(), content.size()), ssize_t(content.size()));
    close(fd);
    return tmpl;
}

bool read_stream(const std::string& content, SampleReader& r, std::vector<float>& out, std::string& err)
{
    std::string path = temp_file(content);
    int fd = open(path.c_str(), O_RDONLY);
    bool ok = r.open(fd, "", err);
    size_t got = 0;
    while (ok && (ok = r.read(out, 1000, got, err)) && got > 0) {
    }
    close(fd);
    unlink(path.c_str());
    return ok;
}

// A frame as the reader gives it.
struct Frame {
    SampleHeader h;
    std::vector<float> rec;
};

// Every frame of a stream, through open / read / next_frame.
bool read_frames(const std::string& content, std::vector<Frame>& frames, std::string& err)
{
    std::string path = temp_file(content);
    int fd = open(path.c_str(), O_RDONLY);
    SampleReader r;
    bool ok = r.open(fd, "", err), more = ok;
    while (ok && more) {
        Frame f;
        f.h = r.header();
        EXPECT_EQ(r.frame_index(), int(frames.size()) + 1);
        size_t got = 0;
        while ((ok = r.read(f.rec, 1000, got, err)) && got > 0) {
        }
        if (ok) {
            frames.push_back(f);
            ok = r.next_frame(more, err);
        }
    }
    close(fd);
    unlink(path.c_str());
    return ok;
}

// A frame: header and records, text or binary.
std::string frame(SampleHeader h, const std::vector<float>& rec, bool binary, bool with_count = true)
{
    h.binary = binary;
    const size_t nf = size_t(h.record_floats());
    if (with_count)
        h.samples = int64_t(rec.size() / nf);
    std::string s = sample_header(h);
    if (binary)
        return s.append(reinterpret_cast<const char*>(rec.data()), rec.size() * sizeof(float));
    for (size_t i = 0; i < rec.size(); i += nf) {
        for (size_t k = 0; k < nf; ++k)
            s += OIIO::Strutil::fmt::format("{:.9g}{}", rec[i + k], k + 1 < nf ? " " : "\n");
    }
    return s;
}

SampleHeader rgb(int w, int h)
{
    SampleHeader hd;
    hd.width = w, hd.height = h;
    hd.channels = {"R", "G", "B"};
    return hd;
}

// The film's image of a frame's records (mitchell: each pixel sums many).
OIIO::ImageBuf image_of(const SampleHeader& h, const std::vector<float>& rec)
{
    FilterParams fp;
    fp.name = "mitchell";
    std::string err;
    auto f = Filter::create(fp, err);
    FilmParams p;
    p.xres = h.width, p.yres = h.height;
    Film film;
    EXPECT_TRUE(film.init(p, *f, int(h.channels.size()), h.alpha_channel(), err)) << err;
    film.add_samples(rec.data(), rec.size() / size_t(h.record_floats()));
    return film.image(h.channels);
}


}  // namespace

TEST(Samples, TextAndBinaryGiveIdenticalImages)
{
    auto rec = random_samples(3000, 20, 15, 4, 11, [](float x, float y, int c) { return x - y + c; });
    SampleHeader h;
    h.width = 20, h.height = 15;
    h.channels = {"R", "G", "B", "A"};
    h.binary = false;
    std::string text = sample_header(h);
    for (size_t i = 0; i < rec.size(); i += 6) {
        char line[256];
        std::snprintf(line, sizeof line, "%.9g %.9g %.9g %.9g %.9g %.9g\n", rec[i], rec[i + 1],
                      rec[i + 2], rec[i + 3], rec[i + 4], rec[i + 5]);
        text += line;
    }
    h.binary = true;
    std::string bin = sample_header(h);
    bin.append(reinterpret_cast<const char*>(rec.data()), rec.size() * sizeof(float));
    SampleReader rt, rb;
    std::vector<float> ot, ob;
    std::string err;
    ASSERT_TRUE(read_stream(text, rt, ot, err)) << err;
    ASSERT_TRUE(read_stream(bin, rb, ob, err)) << err;
    EXPECT_EQ(rt.header().alpha_channel(), 3);
    ASSERT_EQ(ot, rec);
    ASSERT_EQ(ob, rec);
}

TEST(Samples, BadStreamsAreClearErrors)
{
    const std::string good = "HDRSAMPLES 1\nresolution 4 4\nchannels R G B\nformat text\nend\n";
    struct Case { std::string text, want; };
    const Case cases[] = {
        {"P6\n", "not a sample stream"},
        {"HDRSAMPLES 2\n", "version 2"},
        {"HDRSAMPLES 1\nresolution 4 4\nchannels R\nfoo bar\nend\n", "line 4: unknown header key 'foo'"},
        {"HDRSAMPLES 1\nresolution 4 x\nchannels R\nend\n", "line 2: 'resolution'"},
        {"HDRSAMPLES 1\nresolution 4 4\nend\n", "lacks 'channels'"},
        {"HDRSAMPLES 1\nresolution 4 4\nchannels R\n", "no 'end'"},
        {good + "1 2 3 4 5\n1 2 abc 4 5\n", "line 7: 'abc' is not a number"},
        {good + "1 2 3\n", "line 6: 3 numbers, a record has 5"},
        {good + "1 2 3 4 5 6\n", "more than the 5 numbers"},
        {"HDRSAMPLES 1\nresolution 4 4\nchannels R\nformat binary\nend\n" + std::string(10, '\0'),
         "truncated last record (10 of 12 bytes)"},
        {"HDRSAMPLES 1\n" + std::string(70000, '#') + "\n", "longer than 64 KiB"},
    };
    for (const Case& c : cases) {
        SampleReader r;
        std::vector<float> out;
        std::string err;
        EXPECT_FALSE(read_stream(c.text, r, out, err)) << c.want;
        EXPECT_NE(err.find(c.want), std::string::npos) << "got: " << err << " wanted: " << c.want;
    }
}

TEST(Samples, SniffTellsAStreamFromAnImage)
{
    std::string err;
    {
        SniffedInput in;
        ASSERT_TRUE(sniff_input(source_path("data/courtyard.exr"), in, err)) << err;
        EXPECT_FALSE(in.samples);
        EXPECT_GT(in.fd, 0);
        EXPECT_EQ(in.head.substr(0, 4), std::string("\x76\x2f\x31\x01", 4));  // EXR magic
        EXPECT_EQ(in.head.size(), std::string(kSampleMagic).size());
    }
    {
        const std::string stream = "HDRSAMPLES 1\nresolution 2 2\nchannels Y\nend\n1 1 0.5\n";
        const std::string path = temp_file(stream);
        SniffedInput in;
        ASSERT_TRUE(sniff_input(path, in, err)) << err;
        EXPECT_TRUE(in.samples);
        EXPECT_EQ(in.head, kSampleMagic);
        // What was read goes to the reader in front of the rest.
        SampleReader r;
        ASSERT_TRUE(r.open(in.fd, in.head, err)) << err;
        EXPECT_EQ(r.header().width, 2);
        std::vector<float> out;
        size_t got = 0;
        ASSERT_TRUE(r.read(out, 10, got, err)) << err;
        EXPECT_EQ(out, (std::vector<float>{1, 1, 0.5f}));
        in.close();
        EXPECT_EQ(in.fd, -1);
        unlink(path.c_str());
    }
    {
        const std::string path = temp_file("");
        SniffedInput in;
        EXPECT_FALSE(sniff_input(path, in, err));
        EXPECT_EQ(err, "empty file");
        EXPECT_EQ(in.fd, -1);
        unlink(path.c_str());
    }
    {
        const std::string path = temp_file("HDR");  // shorter than the magic: an image to try
        SniffedInput in;
        ASSERT_TRUE(sniff_input(path, in, err)) << err;
        EXPECT_FALSE(in.samples);
        EXPECT_EQ(in.head, "HDR");
        unlink(path.c_str());
    }
    {
        SniffedInput in;
        EXPECT_FALSE(sniff_input("/nonexistent/hdrfilm-nope.exr", in, err));
        EXPECT_EQ(err, "no such file");
    }
    {
        // Standard input: an empty one, and one holding a stream.
        const int saved = dup(0);
        const std::string empty = temp_file(""), stream = temp_file("HDRSAMPLES 1\n");
        int fd = open(empty.c_str(), O_RDONLY);
        dup2(fd, 0);
        close(fd);
        SniffedInput in;
        EXPECT_FALSE(sniff_input("-", in, err));
        EXPECT_EQ(err, "empty input (nothing on standard input)");
        fd = open(stream.c_str(), O_RDONLY);
        dup2(fd, 0);
        close(fd);
        EXPECT_TRUE(sniff_input("-", in, err)) << err;
        EXPECT_EQ(in.fd, 0);
        EXPECT_TRUE(in.samples);
        in.close();  // standard input stays open
        EXPECT_NE(fcntl(0, F_GETFD), -1);
        dup2(saved, 0);
        close(saved);
        unlink(empty.c_str());
        unlink(stream.c_str());
    }
}

TEST(Samples, HeaderWriterRoundTripsCountAndFrame)
{
    SampleHeader h = rgb(8, 6);
    EXPECT_EQ(sample_header(h).find("samples"), std::string::npos);  // a one-frame stream as before
    EXPECT_EQ(sample_header(h).find("frame"), std::string::npos);
    h.samples = 0, h.frame = 1001;
    std::vector<Frame> frames;
    std::string err;
    ASSERT_TRUE(read_frames(sample_header(h), frames, err)) << err;
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_EQ(frames[0].h.samples, 0);
    EXPECT_EQ(frames[0].h.frame, 1001);
    EXPECT_EQ(frames[0].h.width, 8);
}

TEST(Samples, TwoFramesTextAndBinaryEachAsAOneFrameStream)
{
    const SampleHeader h = rgb(24, 16);
    auto a = random_samples(4000, 24, 16, 3, 1, [](float x, float, int c) { return x * 0.1f + c; });
    auto b = random_samples(3000, 24, 16, 3, 2, [](float, float y, int c) { return y * 0.2f - c; });
    for (bool binary : {false, true}) {
        std::vector<Frame> two, one_a, one_b;
        std::string err;
        ASSERT_TRUE(read_frames(frame(h, a, binary) + frame(h, b, binary), two, err)) << err;
        ASSERT_TRUE(read_frames(frame(h, a, binary, false), one_a, err)) << err;
        ASSERT_TRUE(read_frames(frame(h, b, binary, false), one_b, err)) << err;
        ASSERT_EQ(two.size(), 2u) << binary;
        EXPECT_EQ(two[0].h.samples, 4000);
        EXPECT_EQ(two[1].h.samples, 3000);
        EXPECT_EQ(two[0].rec, one_a[0].rec);
        EXPECT_EQ(two[1].rec, one_b[0].rec);
        expect_same_pixels(image_of(two[0].h, two[0].rec), image_of(one_a[0].h, one_a[0].rec));
        expect_same_pixels(image_of(two[1].h, two[1].rec), image_of(one_b[0].h, one_b[0].rec));
    }
}

TEST(Samples, MixedTextAndBinaryFrames)
{
    SampleHeader h = rgb(10, 10);
    auto a = random_samples(50, 10, 10, 3, 3, [](float, float, int c) { return 0.5f + c; });
    auto b = random_samples(70, 10, 10, 3, 4, [](float x, float, int) { return x; });
    SampleHeader g = h;
    g.channels = {"Y", "A"};  // each frame has its own header
    auto c = random_samples(30, 10, 10, 2, 5, [](float, float, int ch) { return ch ? 1.0f : 0.25f; });
    std::vector<Frame> frames;
    std::string err;
    // text, binary, text (with blank lines and a comment before the next header), binary
    std::string s = frame(h, a, false) + frame(h, b, true) + frame(g, c, false) + "\n# next\n\n"
                    + frame(h, a, true);
    ASSERT_TRUE(read_frames(s, frames, err)) << err;
    ASSERT_EQ(frames.size(), 4u);
    EXPECT_FALSE(frames[0].h.binary);
    EXPECT_TRUE(frames[1].h.binary);
    EXPECT_EQ(frames[0].rec, a);
    EXPECT_EQ(frames[1].rec, b);
    EXPECT_EQ(frames[2].h.channels, g.channels);
    EXPECT_EQ(frames[2].h.alpha_channel(), 1);
    EXPECT_EQ(frames[2].rec, c);
    EXPECT_EQ(frames[3].rec, a);
}

TEST(Samples, FrameNumbersDefaultToTheIndex)
{
    SampleHeader h = rgb(4, 4);
    const std::vector<float> one = {1, 1, 1, 1, 1};
    SampleHeader n = h;
    n.frame = 12;
    std::vector<Frame> frames;
    std::string err;
    ASSERT_TRUE(read_frames(frame(h, one, false) + frame(n, one, true) + frame(h, one, false), frames, err)) << err;
    ASSERT_EQ(frames.size(), 3u);
    EXPECT_EQ(frames[0].h.frame, 1);
    EXPECT_EQ(frames[1].h.frame, 12);
    EXPECT_EQ(frames[2].h.frame, 3);  // the index, whatever the numbers before
}

TEST(Samples, LastFrameWithoutCountRunsToTheEnd)
{
    SampleHeader h = rgb(6, 6);
    auto a = random_samples(20, 6, 6, 3, 6, [](float, float, int) { return 1.0f; });
    auto b = random_samples(33, 6, 6, 3, 7, [](float, float, int) { return 2.0f; });
    for (bool binary : {false, true}) {
        std::vector<Frame> frames;
        std::string err;
        ASSERT_TRUE(read_frames(frame(h, a, binary) + frame(h, b, binary, false), frames, err)) << err;
        ASSERT_EQ(frames.size(), 2u);
        EXPECT_EQ(frames[1].h.samples, -1);
        EXPECT_EQ(frames[1].rec, b);
    }
}

TEST(Samples, AFrameOfNoSamples)
{
    SampleHeader h = rgb(5, 4);
    auto a = random_samples(10, 5, 4, 3, 8, [](float, float, int) { return 1.0f; });
    for (bool binary : {false, true}) {
        std::vector<Frame> frames;
        std::string err;
        ASSERT_TRUE(read_frames(frame(h, {}, binary) + frame(h, a, binary) + frame(h, {}, binary), frames, err))
            << err;
        ASSERT_EQ(frames.size(), 3u);
        EXPECT_EQ(frames[0].h.samples, 0);
        EXPECT_TRUE(frames[0].rec.empty());
        EXPECT_EQ(frames[1].rec, a);
        EXPECT_TRUE(frames[2].rec.empty());
        OIIO::ImageBuf img = image_of(frames[0].h, frames[0].rec);
        EXPECT_EQ(img.spec().width, 5);
        EXPECT_EQ(px(img, 2, 2, 0), 0.0f);  // no samples: no weight, 0
    }
}

TEST(Samples, BadFramesAreErrorsNamingTheFrame)
{
    SampleHeader h = rgb(4, 4);
    auto a = random_samples(20, 4, 4, 3, 9, [](float, float, int) { return 1.0f; });
    auto b = random_samples(10, 4, 4, 3, 10, [](float, float, int) { return 1.0f; });
    std::string b20t = frame(h, b, false), b20b = frame(h, b, true);  // 10 records that say 20
    for (std::string* s : {&b20t, &b20b})
        s->replace(s->find("samples 10"), 10, "samples 20");
    // Lines count from the frame's first: 7 header lines, then the records.
    // A frame is named with its first byte's offset in the stream: frame 2's
    // is the size of frame 1 (at, at_b: text and binary).
    struct Case { std::string text, want; };
    const std::string at = OIIO::Strutil::fmt::format("frame 2 (byte {})", frame(h, a, false).size()),
                      at_b = OIIO::Strutil::fmt::format("frame 2 (byte {})", frame(h, a, true).size());
    const Case cases[] = {
        {frame(h, a, false) + b20t, at + ": the stream ends after 10 of 20 records"},
        {frame(h, a, true) + b20b, at_b + ": the stream ends after 10 of 20 records"},
        {frame(h, a, false) + "1 2 3\n", "frame 1 (byte 0), line 28: 6 bytes after its 20 records are not a new header"},
        {frame(h, a, true) + "xyz", "frame 1 (byte 0): 3 bytes after its 20 records are not a new header"},
        {frame(h, a, true) + "HDRSAMPLES 1\nresolution 4 4\nend\n", at_b + ": the header lacks 'channels'"},
        {frame(h, a, false) + "HDRSAMPLES 1\nresolution 4 4\nchannels R\nfoo 1\nend\n",
         at + ", line 4: unknown header key 'foo'"},
        {frame(h, a, false) + "HDRSAMPLES 2\n", at + ": sample stream version 2 is not supported"},
        {frame(h, a, false) + "HDRSAMPLESX\n", at + ", line 1: not a frame's header"},
        {frame(h, a, false) + frame(h, b, false).insert(frame(h, b, false).find("end\n") + 4, "1 2 x 4 5\n"),
         at + ", line 8: 'x' is not a number"},
        {b20t + frame(h, a, false), "frame 1 (byte 0), line 18: a new header after 10 of 20 records"},
        {frame(h, b, false, false) + frame(h, a, false),
         "line 17: a new header, but this frame's has no 'samples N'"},
        {frame(h, a, true) + frame(h, b, true).substr(0, frame(h, b, true).size() - 3),
         at_b + ": truncated last record (17 of 20 bytes)"},
        {"HDRSAMPLES 1\nresolution 4 4\nchannels R\nsamples -1\nend\n", "line 4: 'samples' needs"},
        {"HDRSAMPLES 1\nresolution 4 4\nchannels R\nframe x\nend\n", "line 4: 'frame' needs"},
    };
    for (const Case& c : cases) {
        std::vector<Frame> frames;
        std::string err;
        EXPECT_FALSE(read_frames(c.text, frames, err)) << c.want;
        EXPECT_EQ(err.substr(0, c.want.size()), c.want) << "got: " << err;
    }
}

TEST(Samples, AFrameEndsWithoutWaitingForTheNext)
{
    // A renderer still running: frame 1 is complete as soon as its records
    // are in, before frame 2 (or the end of the stream) arrives.
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    SampleHeader h = rgb(4, 4);
    auto a = random_samples(500, 4, 4, 3, 11, [](float, float, int) { return 1.0f; });
    const std::string first = frame(h, a, true), second = frame(h, a, false);
    std::atomic<bool> frame1_done{false}, timed_out{false};
    std::thread renderer([&] {
        EXPECT_EQ(write(fds[1], first.data(), first.size()), ssize_t(first.size()));
        for (int i = 0; i < 500 && !frame1_done; ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        timed_out = !frame1_done;
        EXPECT_EQ(write(fds[1], second.data(), second.size()), ssize_t(second.size()));
        close(fds[1]);
    });
    SampleReader r;
    std::string err;
    ASSERT_TRUE(r.open(fds[0], "", err)) << err;
    std::vector<float> out;
    size_t got = 0;
    while (r.read(out, 100, got, err) && got > 0) {
    }
    frame1_done = true;
    EXPECT_EQ(out, a);
    bool more = false;
    EXPECT_TRUE(r.next_frame(more, err)) << err;
    EXPECT_TRUE(more);
    out.clear();
    while (r.read(out, 100, got, err) && got > 0) {
    }
    EXPECT_TRUE(r.next_frame(more, err)) << err;
    EXPECT_FALSE(more);
    renderer.join();
    close(fds[0]);
    EXPECT_FALSE(timed_out);
    EXPECT_EQ(out, a);
}
