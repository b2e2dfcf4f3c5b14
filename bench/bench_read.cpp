// Reading a frame: hdrfilm's read_image (as every tool reads a file) and
// read_image_from_memory (as every tool reads a stream's frame, from the
// file's bytes) against OIIO's own read of the same file as float
// (ImageBuf::read, with OpenEXR's core library, the faster of OIIO's two
// OpenEXR readers), each the best of five in CPU time (all threads) and wall
// time, and whether they give the same floats.  One read before the first
// file's is not counted (the thread pool's start and the first frame's pages).
//   bench_read FILE...
#include "hdrfilm/imageio.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/timer.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <malloc.h>
#include <iterator>
#include <vector>

using namespace hdrfilm;

namespace {

struct Best {
    double cpu = 1e30, wall = 1e30;
};

void measure(Best& b, const std::function<void()>& f)
{
    const clock_t c0 = clock();
    OIIO::Timer t;
    f();
    b.wall = std::min(b.wall, t());
    b.cpu = std::min(b.cpu, double(clock() - c0) / CLOCKS_PER_SEC);
}

}  // namespace

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_read FILE...\n");
        return 2;
    }
    std::printf("%-28s %-12s %12s %12s %12s %12s %12s %12s  %s\n", "file", "compression",
                "file cpu ms", "stream cpu", "OIIO cpu ms", "file wall", "stream wall", "OIIO wall",
                "same floats");
    // The heap as every tool sets it (Tool::Tool): a frame's buffer is kept
    // for the next frame instead of being mapped afresh, so the reads are
    // timed as a tool makes them on a stream, without the page faults of a
    // fresh frame.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    {
        OIIO::ImageBuf warm;
        std::string err;
        read_image(argv[1], warm, err);
    }
    for (int a = 1; a < argc; ++a) {
        Best ours, stream, oiio;
        std::ifstream f(argv[a], std::ios::binary);
        const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(f)),
                                               std::istreambuf_iterator<char>());
        bool same = true;
        std::string comp;
        for (int run = 0; run < 5; ++run) {
            OIIO::ImageBuf mine, mem, ref;
            std::string err;
            measure(ours, [&] {
                if (!read_image(argv[a], mine, err))
                    std::fprintf(stderr, "bench_read: %s: %s\n", argv[a], err.c_str());
            });
            measure(stream, [&] {
                if (!read_image_from_memory(bytes, mem, err))
                    std::fprintf(stderr, "bench_read: %s (from memory): %s\n", argv[a], err.c_str());
            });
            OIIO::attribute("openexr:core", 1);
            measure(oiio, [&] {
                ref.reset(argv[a]);
                ref.read(0, 0, true, OIIO::TypeFloat);
            });
            OIIO::attribute("openexr:core", 0);
            comp = ref.spec().get_string_attribute("compression", "-");
            same = same && mine.initialized() && ref.spec().image_bytes() == mine.spec().image_bytes()
                   && std::memcmp(ref.localpixels(), mine.localpixels(), ref.spec().image_bytes()) == 0
                   && mem.initialized() && ref.spec().image_bytes() == mem.spec().image_bytes()
                   && std::memcmp(ref.localpixels(), mem.localpixels(), ref.spec().image_bytes()) == 0;
        }
        const char* name = std::strrchr(argv[a], '/') ? std::strrchr(argv[a], '/') + 1 : argv[a];
        std::printf("%-28s %-12s %12.1f %12.1f %12.1f %12.1f %12.1f %12.1f  %s\n", name,
                    comp.c_str(), 1000 * ours.cpu, 1000 * stream.cpu, 1000 * oiio.cpu,
                    1000 * ours.wall, 1000 * stream.wall, 1000 * oiio.wall, same ? "yes" : "NO");
    }
    return 0;
}
