// Frame sequences: patterns, --frames lists, files on disk.
#include "hdrfilm/sequence.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

using namespace hdrfilm;

namespace {

std::vector<int> frames_of(const std::string& spec)
{
    std::vector<int> f;
    std::string err;
    EXPECT_TRUE(parse_frames(spec, f, err)) << spec << ": " << err;
    return f;
}

// The error for a spec that must be refused (and that it leaves no frames).
std::string refused(const std::string& spec)
{
    std::vector<int> f = {99};
    std::string err;
    EXPECT_FALSE(parse_frames(spec, f, err)) << "'" << spec << "' was accepted";
    EXPECT_TRUE(f.empty()) << spec;
    EXPECT_FALSE(err.empty()) << spec;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
    return err;
}

std::string temp_dir()
{
    char tmpl[] = "/tmp/hdrfilm-seq-XXXXXX";
    return std::string(mkdtemp(tmpl));
}

void touch(const std::string& path)
{
    std::ofstream(path) << "x";
}

}  // namespace

TEST(FramePattern, Recognised)
{
    EXPECT_TRUE(has_frame_pattern("out.#.png"));
    EXPECT_TRUE(has_frame_pattern("out.@@@.png"));
    EXPECT_TRUE(has_frame_pattern("out.#@@.png"));
    EXPECT_TRUE(has_frame_pattern("f.%04d.exr"));
    EXPECT_TRUE(has_frame_pattern("f.%d.exr"));
    EXPECT_TRUE(has_frame_pattern("f.%4d.exr"));  // refused by parse, but meant as one
    EXPECT_TRUE(has_frame_pattern("#"));
    EXPECT_FALSE(has_frame_pattern("out.png"));
    EXPECT_FALSE(has_frame_pattern(""));
    EXPECT_FALSE(has_frame_pattern("50%.png"));
    EXPECT_FALSE(has_frame_pattern("f.%x.exr"));
    EXPECT_FALSE(has_frame_pattern("f.%04.exr"));
    EXPECT_FALSE(has_frame_pattern("-"));
}

TEST(FramePattern, Parsed)
{
    FramePattern p;
    std::string err;
    ASSERT_TRUE(parse_frame_pattern("shots/a.#.exr", p, err)) << err;
    EXPECT_EQ(p.prefix, "shots/a.");
    EXPECT_EQ(p.suffix, ".exr");
    EXPECT_EQ(p.digits, 4);
    ASSERT_TRUE(parse_frame_pattern("@@@", p, err));
    EXPECT_EQ(p.prefix, "");
    EXPECT_EQ(p.suffix, "");
    EXPECT_EQ(p.digits, 3);
    ASSERT_TRUE(parse_frame_pattern("x##y", p, err));  // a run adds up
    EXPECT_EQ(p.digits, 8);
    ASSERT_TRUE(parse_frame_pattern("x#@@y", p, err));
    EXPECT_EQ(p.digits, 6);
    ASSERT_TRUE(parse_frame_pattern("f_%010d.tif", p, err));
    EXPECT_EQ(p.digits, 10);
    EXPECT_EQ(p.prefix, "f_");
    ASSERT_TRUE(parse_frame_pattern("f%d", p, err));
    EXPECT_EQ(p.digits, 0);
    ASSERT_TRUE(parse_frame_pattern("f%0d", p, err));
    EXPECT_EQ(p.digits, 0);
    ASSERT_TRUE(parse_frame_pattern("50%_f.#.exr", p, err));  // a lone '%' is literal
    EXPECT_EQ(p.prefix, "50%_f.");

    EXPECT_FALSE(parse_frame_pattern("plain.exr", p, err));
    EXPECT_NE(err.find("no frame pattern"), std::string::npos) << err;
    EXPECT_FALSE(parse_frame_pattern("a.#.b.#.exr", p, err));
    EXPECT_NE(err.find("more than one"), std::string::npos) << err;
    EXPECT_FALSE(parse_frame_pattern("a.%04d.#.exr", p, err));
    EXPECT_FALSE(parse_frame_pattern("f.%4d.exr", p, err));
    EXPECT_NE(err.find("%04d"), std::string::npos) << err;
    EXPECT_FALSE(parse_frame_pattern("f.%021d.exr", p, err));
    EXPECT_FALSE(parse_frame_pattern("f.######.exr", p, err));  // 24 digits
    EXPECT_TRUE(parse_frame_pattern("f.#####.exr", p, err));    // 20
}

TEST(FrameName, EveryPatternKind)
{
    EXPECT_EQ(frame_name("out.#.png", 7), "out.0007.png");
    EXPECT_EQ(frame_name("out.@.png", 7), "out.7.png");
    EXPECT_EQ(frame_name("out.@@@.png", 7), "out.007.png");
    EXPECT_EQ(frame_name("out.#@@.png", 7), "out.000007.png");
    EXPECT_EQ(frame_name("f.%03d.exr", 12), "f.012.exr");
    EXPECT_EQ(frame_name("f.%04d.exr", 12), "f.0012.exr");
    EXPECT_EQ(frame_name("f.%d.exr", 12), "f.12.exr");
    EXPECT_EQ(frame_name("f.%010d.exr", 12), "f.0000000012.exr");
    EXPECT_EQ(frame_name("dir.d/f_#", 1001), "dir.d/f_1001");
    EXPECT_EQ(frame_name("#.exr", 0), "0000.exr");
    EXPECT_EQ(frame_name("plain.exr", 3), "plain.exr");
    // Only the first pattern, as oiiotool.
    EXPECT_EQ(frame_name("a.#.b.#", 5), "a.0005.b.#");
}

TEST(FrameName, MoreDigitsThanThePadding)
{
    EXPECT_EQ(frame_name("f.#.exr", 12345), "f.12345.exr");
    EXPECT_EQ(frame_name("f.@.exr", 123), "f.123.exr");
    EXPECT_EQ(frame_name("f.%02d.exr", 100000), "f.100000.exr");
    EXPECT_EQ(frame_name("f.#.exr", 2147483647), "f.2147483647.exr");
}

TEST(FrameName, NegativeFramesAsPrintf)
{
    // printf's %04d: the sign counts in the width.
    EXPECT_EQ(frame_name("f.#.exr", -7), "f.-007.exr");
    EXPECT_EQ(frame_name("f.#.exr", -1234), "f.-1234.exr");
    EXPECT_EQ(frame_name("f.@.exr", -3), "f.-3.exr");
    EXPECT_EQ(frame_name("f.%d.exr", -3), "f.-3.exr");
    EXPECT_EQ(frame_name("f.#.exr", -2147483647 - 1), "f.-2147483648.exr");
}

TEST(ParseFrames, RangesStepsLists)
{
    EXPECT_EQ(frames_of("7"), std::vector<int>({7}));
    EXPECT_EQ(frames_of("0"), std::vector<int>({0}));
    EXPECT_EQ(frames_of("1-5"), std::vector<int>({1, 2, 3, 4, 5}));
    EXPECT_EQ(frames_of("3-3"), std::vector<int>({3}));
    EXPECT_EQ(frames_of("1-10x2"), std::vector<int>({1, 3, 5, 7, 9}));
    EXPECT_EQ(frames_of("1-10x3"), std::vector<int>({1, 4, 7, 10}));
    EXPECT_EQ(frames_of("1-5x10"), std::vector<int>({1}));
    EXPECT_EQ(frames_of("1,5,9-12"), std::vector<int>({1, 5, 9, 10, 11, 12}));
    EXPECT_EQ(frames_of("3,4,10-20x2"), std::vector<int>({3, 4, 10, 12, 14, 16, 18, 20}));
    // In the order given, repeats kept (as oiiotool).
    EXPECT_EQ(frames_of("9,1,9"), std::vector<int>({9, 1, 9}));
    std::vector<int> big = frames_of("1001-1100");
    ASSERT_EQ(big.size(), 100u);
    EXPECT_EQ(big.front(), 1001);
    EXPECT_EQ(big.back(), 1100);
}

TEST(ParseFrames, BackwardsAndComplementAsOiiotool)
{
    // oiiotool: "The frame range may be forwards (1-5) or backwards (5-1)".
    EXPECT_EQ(frames_of("5-1"), std::vector<int>({5, 4, 3, 2, 1}));
    EXPECT_EQ(frames_of("10-1x3"), std::vector<int>({10, 7, 4, 1}));
    // "1-5y2 means 2, 4".
    EXPECT_EQ(frames_of("1-5y2"), std::vector<int>({2, 4}));
    EXPECT_EQ(frames_of("1-10y3"), std::vector<int>({2, 3, 5, 6, 8, 9}));
    // A negative step counts down from the larger end.
    EXPECT_EQ(frames_of("1-10x-3"), std::vector<int>({10, 7, 4, 1}));
    EXPECT_EQ(frames_of("10-1x-3"), std::vector<int>({10, 7, 4, 1}));
}

TEST(ParseFrames, NegativeFrames)
{
    EXPECT_EQ(frames_of("-3"), std::vector<int>({-3}));
    EXPECT_EQ(frames_of("-3--1"), std::vector<int>({-3, -2, -1}));
    EXPECT_EQ(frames_of("-10--2x4"), std::vector<int>({-10, -6, -2}));
    EXPECT_EQ(frames_of("1--2"), std::vector<int>({1, 0, -1, -2}));  // 1 down to -2
    EXPECT_EQ(frames_of("-2-1"), std::vector<int>({-2, -1, 0, 1}));
    EXPECT_EQ(frames_of("-2147483648"), std::vector<int>({-2147483647 - 1}));
    EXPECT_EQ(frames_of("2147483646-2147483647"), std::vector<int>({2147483646, 2147483647}));
    EXPECT_EQ(frames_of("-2147483648--2147483647"),
              std::vector<int>({-2147483647 - 1, -2147483647}));
}

TEST(ParseFrames, EveryMalformedSpec)
{
    EXPECT_NE(refused("").find("empty"), std::string::npos);
    EXPECT_NE(refused("1-").find("no end"), std::string::npos);
    refused("-");
    refused("a-b");
    refused("a");
    refused("1-b");
    EXPECT_NE(refused("1-10x0").find("step is 0"), std::string::npos);
    refused("1-10y0");
    EXPECT_NE(refused("1-10x").find("no step"), std::string::npos);
    refused("1-10y");
    refused("1-10x2x3");
    refused("1-10z2");
    refused("1---2");
    refused("--1");
    refused("1-2-3");
    refused("1x2");  // a step needs a range
    EXPECT_NE(refused("1,2,").find("comma"), std::string::npos);
    refused(",1");
    refused("1,,2");
    refused(",");
    refused(" 1");
    refused("1 ");
    refused("1, 2");
    refused("1 - 5");
    refused("+1");
    refused("1.5");
    refused("0x10");
    refused("1e3");
    EXPECT_NE(refused("2147483648").find("out of range"), std::string::npos);
    refused("-2147483649");
    refused("1-99999999999999999999");
    refused("1-10x99999999999");
    EXPECT_NE(refused("1-1000001").find("more than"), std::string::npos);
    refused("1-600000,1-600000");  // the limit is for the whole list
    refused("-2147483648-2147483647");
    EXPECT_NE(refused("1-10y1").find("no frames"), std::string::npos);
    EXPECT_EQ(frames_of("1-1000000").size(), 1000000u);
}

TEST(FrameOf, RoundTrips)
{
    const std::vector<std::string> patterns
        = {"f.#.exr", "f.@.exr", "f.@@@.exr", "f.%05d.exr", "f.%d.exr", "d/x_#@@", "#"};
    for (const std::string& pat : patterns)
        for (int n : {0, 1, 7, 12, 999, 1001, 12345, 1234567, 2147483647, -1, -7, -1234,
                      -2147483647 - 1}) {
            int got = 123456;
            const std::string name = frame_name(pat, n);
            EXPECT_TRUE(frame_of(pat, name, got)) << pat << " " << name;
            EXPECT_EQ(got, n) << pat << " " << name;
        }
}

TEST(FrameOf, OnlyCanonicalNames)
{
    int n = 0;
    EXPECT_TRUE(frame_of("f.#.exr", "f.0012.exr", n));
    EXPECT_EQ(n, 12);
    EXPECT_TRUE(frame_of("f.#.exr", "f.12345.exr", n));
    EXPECT_EQ(n, 12345);
    EXPECT_FALSE(frame_of("f.#.exr", "f.12.exr", n));     // too few digits
    EXPECT_FALSE(frame_of("f.#.exr", "f.00012.exr", n));  // frame 12 is f.0012.exr
    EXPECT_FALSE(frame_of("f.#.exr", "f.-0007.exr", n));  // -7 is f.-007.exr
    EXPECT_FALSE(frame_of("f.#.exr", "f.0012.exr.tmp", n));
    EXPECT_FALSE(frame_of("f.#.exr", ".f.0012.exr.XXXXXX", n));
    EXPECT_FALSE(frame_of("f.#.exr", "g.0012.exr", n));
    EXPECT_FALSE(frame_of("f.#.exr", "f..exr", n));
    EXPECT_FALSE(frame_of("f.#.exr", "f.exr", n));
    EXPECT_FALSE(frame_of("f.#.exr", "f.00a2.exr", n));
    EXPECT_FALSE(frame_of("f.#.exr", "f.+012.exr", n));
    EXPECT_FALSE(frame_of("f.#.exr", "f. 012.exr", n));
    EXPECT_FALSE(frame_of("f.#.exr", "f.99999999999.exr", n));  // past int
    EXPECT_FALSE(frame_of("f.#.exr", "f.-000.exr", n));
    EXPECT_FALSE(frame_of("f.%d.exr", "f.07.exr", n));
    EXPECT_TRUE(frame_of("f.%d.exr", "f.7.exr", n));
    EXPECT_EQ(n, 7);
    EXPECT_TRUE(frame_of("f.%d.exr", "f.0.exr", n));
    EXPECT_EQ(n, 0);
    // Whole paths are compared.
    EXPECT_FALSE(frame_of("a/f.#.exr", "b/f.0001.exr", n));
    EXPECT_FALSE(frame_of("a/f.#.exr", "f.0001.exr", n));
    EXPECT_TRUE(frame_of("a/f.#.exr", "a/f.0001.exr", n));
    // Bad patterns match nothing.
    EXPECT_FALSE(frame_of("f.exr", "f.exr", n));
    EXPECT_FALSE(frame_of("f.#.#.exr", "f.0001.#.exr", n));
    EXPECT_FALSE(frame_of("f.%4d.exr", "f.   1.exr", n));
}

TEST(ExistingFrames, GapsAndNonMatchingFiles)
{
    const std::string dir = temp_dir();
    for (int f : {1001, 1002, 1004, 1010, 12345})
        touch(dir + "/f." + std::to_string(f) + ".exr");
    touch(dir + "/f.0007.exr");
    touch(dir + "/f.-007.exr");       // frame -7, as frame_name writes it
    touch(dir + "/f.12.exr");         // too few digits for '#'
    touch(dir + "/f.00012.exr");      // not how frame 12 is written
    touch(dir + "/f.0012.exr.tmp");   // a different suffix
    touch(dir + "/.f.0013.exr.Ab12Cd");  // a hidden temporary of write_image
    touch(dir + "/g.0014.exr");
    touch(dir + "/f.0015.exr.exr");
    touch(dir + "/f.0016.EXR");
    ASSERT_EQ(mkdir((dir + "/f.0017.exr").c_str(), 0755), 0);  // a folder is no frame
    ASSERT_EQ(symlink((dir + "/f.1001.exr").c_str(), (dir + "/f.0018.exr").c_str()), 0);
    ASSERT_EQ(symlink((dir + "/nowhere").c_str(), (dir + "/f.0019.exr").c_str()), 0);

    std::vector<int> frames;
    std::string err;
    ASSERT_TRUE(existing_frames(dir + "/f.#.exr", frames, err)) << err;
    EXPECT_EQ(frames, std::vector<int>({-7, 7, 18, 1001, 1002, 1004, 1010, 12345}));
    for (int f : frames)
        EXPECT_EQ(access(frame_name(dir + "/f.#.exr", f).c_str(), F_OK), 0) << f;

    ASSERT_TRUE(existing_frames(dir + "/f.%d.exr", frames, err)) << err;
    EXPECT_EQ(frames, std::vector<int>({12, 1001, 1002, 1004, 1010, 12345}));
    ASSERT_TRUE(existing_frames(dir + "/f.@@.exr", frames, err)) << err;
    EXPECT_EQ(frames, std::vector<int>({12, 1001, 1002, 1004, 1010, 12345}));
    ASSERT_TRUE(existing_frames(dir + "/f.%05d.exr", frames, err)) << err;
    EXPECT_EQ(frames, std::vector<int>({12, 12345}));
    ASSERT_TRUE(existing_frames(dir + "/g.#.exr", frames, err)) << err;
    EXPECT_EQ(frames, std::vector<int>({14}));
    ASSERT_TRUE(existing_frames(dir + "/none.#.exr", frames, err)) << err;
    EXPECT_TRUE(frames.empty());
}

TEST(ExistingFrames, NumbersBeyondIntAreRefused)
{
    // A file that the pattern names with a number beyond int was skipped
    // unsaid: f.0001.exr and f.99999999999.exr were a shot of one frame.
    const std::string dir = temp_dir();
    touch(dir + "/f.0001.exr");
    touch(dir + "/f.99999999999.exr");
    touch(dir + "/f.2147483648.exr");
    std::vector<int> frames = {5};
    std::string err, bad;
    EXPECT_FALSE(existing_frames(dir + "/f.#.exr", frames, err, &bad));
    EXPECT_TRUE(frames.empty());
    EXPECT_EQ(bad, dir + "/f.2147483648.exr");  // the first by name
    EXPECT_NE(err.find("frame number 2147483648 is out of range (-2147483648 to 2147483647)"),
              std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
    // Below int too, and through expand_names(), whose `bad` is the file.
    touch(dir + "/g.-2147483649.exr");
    touch(dir + "/g.0002.exr");
    std::vector<SequenceFile> files;
    EXPECT_FALSE(expand_names({dir + "/g.#.exr"}, {}, files, bad, err));
    EXPECT_EQ(bad, dir + "/g.-2147483649.exr");
    EXPECT_NE(err.find("frame number -2147483649 is out of range"), std::string::npos) << err;
    // int's own ends are frames.  A name that is not printf's spelling of a
    // number is no frame, however long (as f.00012.exr is not frame 12),
    // and neither is a folder.
    touch(dir + "/h.2147483647.exr");
    touch(dir + "/h.-2147483648.exr");
    touch(dir + "/h.099999999999.exr");
    touch(dir + "/h.-099999999999.exr");
    touch(dir + "/h.-0.exr");
    touch(dir + "/h.9999999999x.exr");
    ASSERT_EQ(mkdir((dir + "/h.99999999999.exr").c_str(), 0755), 0);
    ASSERT_TRUE(existing_frames(dir + "/h.#.exr", frames, err, &bad)) << err;
    EXPECT_EQ(frames, std::vector<int>({-2147483647 - 1, 2147483647}));
    // Unpadded and wider patterns alike; a relative pattern's file is named
    // as the pattern names it.
    touch(dir + "/k.12345678901234567890123.exr");
    EXPECT_FALSE(existing_frames(dir + "/k.%d.exr", frames, err, &bad));
    EXPECT_EQ(bad, dir + "/k.12345678901234567890123.exr");
    touch(dir + "/m.00000000099999999999.exr");
    EXPECT_FALSE(existing_frames(dir + "/m.%020d.exr", frames, err, &bad));
    EXPECT_EQ(bad, dir + "/m.00000000099999999999.exr");
    char cwd[4096];
    ASSERT_TRUE(getcwd(cwd, sizeof(cwd)));
    ASSERT_EQ(chdir(dir.c_str()), 0);
    EXPECT_FALSE(existing_frames("f.#.exr", frames, err, &bad));
    EXPECT_EQ(bad, "f.2147483648.exr");
    ASSERT_EQ(chdir(cwd), 0);
}

TEST(ExistingFrames, RelativePatternAndErrors)
{
    const std::string dir = temp_dir();
    touch(dir + "/r_0003.png");
    touch(dir + "/r_0001.png");
    char cwd[4096];
    ASSERT_TRUE(getcwd(cwd, sizeof(cwd)));
    ASSERT_EQ(chdir(dir.c_str()), 0);
    std::vector<int> frames;
    std::string err;
    EXPECT_TRUE(existing_frames("r_#.png", frames, err)) << err;
    EXPECT_EQ(frames, std::vector<int>({1, 3}));
    ASSERT_EQ(chdir(cwd), 0);

    frames = {5};
    EXPECT_FALSE(existing_frames(dir + "/no/such/f.#.exr", frames, err));
    EXPECT_EQ(err, "no such folder");
    EXPECT_TRUE(frames.empty());
    EXPECT_FALSE(existing_frames(dir + "/r_0001.png/f.#.exr", frames, err));
    EXPECT_NE(err.find("not a folder"), std::string::npos) << err;
    EXPECT_FALSE(existing_frames(dir + "/plain.exr", frames, err));
    EXPECT_NE(err.find("no frame pattern"), std::string::npos) << err;
    EXPECT_FALSE(existing_frames(dir + "/s.#/f.#.exr", frames, err));
    EXPECT_NE(err.find("more than one"), std::string::npos) << err;
    EXPECT_FALSE(existing_frames(dir + "/shot#/f.exr", frames, err));
    EXPECT_NE(err.find("folder name"), std::string::npos) << err;
    // A folder that cannot be read.  Root reads any folder, so as root the
    // check runs in a child that has given root up (to nobody, 65534).
    ASSERT_EQ(mkdir((dir + "/locked").c_str(), 0), 0);
    auto unreadable = [&](std::string& e) {
        std::vector<int> fr;
        return !existing_frames(dir + "/locked/f.#.exr", fr, e) && fr.empty()
               && e.find("cannot read the folder") != std::string::npos;
    };
    if (geteuid() != 0) {
        EXPECT_TRUE(unreadable(err)) << err;
    } else {
        ASSERT_EQ(chmod(dir.c_str(), 0755), 0);  // (mkdtemp's 0700 would stop nobody first)
        const pid_t pid = fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            std::string e;
            if (setgid(65534) != 0 || setuid(65534) != 0)
                _exit(3);
            _exit(unreadable(e) ? 0 : 1);
        }
        int status = 0;
        ASSERT_EQ(waitpid(pid, &status, 0), pid);
        EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
    }
}

TEST(NumberInName, TheDigitsThatEndTheName)
{
    int n = -1;
    EXPECT_TRUE(number_in_name("f.1001.exr", n));
    EXPECT_EQ(n, 1001);
    EXPECT_TRUE(number_in_name("/shots/sc01/shot_0007.tif", n));
    EXPECT_EQ(n, 7);
    EXPECT_TRUE(number_in_name("render0000.exr", n));
    EXPECT_EQ(n, 0);
    EXPECT_TRUE(number_in_name("12", n));
    EXPECT_EQ(n, 12);
    for (const char* none : {"a.exr", "v2_final.exr", "dir7/a.exr", "f.1001.exr.bak0x", "f.1234567890.exr"})
        EXPECT_FALSE(number_in_name(none, n)) << none;
}

TEST(ExpandNames, SeveralPlainNamesAreNumberedByTheirNames)
{
    std::vector<SequenceFile> files;
    std::string bad, err;
    ASSERT_TRUE(expand_names({"h.0007.exr", "h.0008.exr", "x/h.0010.exr"}, {}, files, bad, err)) << err;
    ASSERT_EQ(files.size(), 3u);
    EXPECT_EQ(files[0].number, 7);
    EXPECT_EQ(files[2].number, 10);
    EXPECT_TRUE(files[0].numbered && files[1].numbered && files[2].numbered);
    // One name without a number, or two with the same: none numbered (the
    // reader numbers them by their place).
    for (std::vector<std::string> names : {std::vector<std::string>{"h.0007.exr", "b.exr"},
                                           std::vector<std::string>{"a/f.0001.exr", "b/f.0001.exr"}}) {
        ASSERT_TRUE(expand_names(names, {}, files, bad, err)) << err;
        ASSERT_EQ(files.size(), 2u);
        EXPECT_FALSE(files[0].numbered || files[1].numbered) << names[0] << " " << names[1];
    }
    // A lone plain name is not a sequence; a pattern's frames are numbered,
    // frame 0 too.
    ASSERT_TRUE(expand_names({"f.1001.exr"}, {}, files, bad, err));
    EXPECT_FALSE(files[0].numbered);
    ASSERT_TRUE(expand_names({"f.#.exr"}, {0, 3}, files, bad, err));
    ASSERT_EQ(files.size(), 2u);
    EXPECT_TRUE(files[0].numbered);
    EXPECT_EQ(files[0].number, 0);
    EXPECT_EQ(files[0].path, "f.0000.exr");
}

TEST(ExpandNames, TwoFrameMarkersAreRefusedWithFramesToo)
{
    // With --frames's numbers the names were made from the first marker,
    // the second left as text (f.0001.#.exr).
    std::vector<SequenceFile> files;
    std::string bad, err;
    for (const char* name : {"f.#.#.exr", "f.#.%04d.exr", "f.@.%d.exr"}) {
        EXPECT_FALSE(expand_names({name}, {1, 2}, files, bad, err)) << name;
        EXPECT_EQ(bad, name);
        EXPECT_NE(err.find("more than one frame pattern"), std::string::npos) << err;
    }
}
