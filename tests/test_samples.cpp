// hdrfilter's sample stream: the header, text and binary records, errors,
// and telling a stream from an image.
#include "hdrfilm/samples.h"
#include "util.h"

#include <cstdio>
#include <fcntl.h>
#include <random>
#include <unistd.h>

using namespace hdrfilm;
using namespace hdrfilm_test;

namespace {

// Random records (x, y, value...) over a w x h raster.
std::vector<float> random_samples(int n, int w, int h, int nch, unsigned seed,
                                  const std::function<float(float, float, int)>& L)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> ux(0, float(w)), uy(0, float(h));
    std::vector<float> r;
    for (int i = 0; i < n; ++i) {
        float x = ux(rng), y = uy(rng);
        r.push_back(x), r.push_back(y);
        for (int c = 0; c < nch; ++c)
            r.push_back(L(x, y, c));
    }
    return r;
}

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
