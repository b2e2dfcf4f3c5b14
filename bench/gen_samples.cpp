// A binary sample stream (docs/samples.md) for the benchmarks: N samples
// of R G B into a W x H film, in random order or in scanline order (rows of
// pixels, the samples of a pixel jittered inside it), the scene
// bench_film's.
//   gen_samples W H N random|scanline > stream
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

int main(int argc, char** argv)
{
    if (argc != 5 || (std::strcmp(argv[4], "random") && std::strcmp(argv[4], "scanline"))) {
        std::fprintf(stderr, "usage: gen_samples W H N random|scanline > stream\n");
        return 2;
    }
    const int W = std::atoi(argv[1]), H = std::atoi(argv[2]);
    const size_t n = size_t(std::atof(argv[3]));
    const bool scan = !std::strcmp(argv[4], "scanline");
    std::printf("HDRSAMPLES 1\nresolution %d %d\nchannels R G B\nformat binary\nsamples %zu\nend\n",
                W, H, n);
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(0, 1);
    const double per_pixel = double(n) / (double(W) * H);
    std::vector<float> buf;
    buf.reserve(5 << 16);
    for (size_t i = 0; i < n; ++i) {
        float x, y;
        if (scan) {
            const size_t pix = std::min(size_t(double(i) / per_pixel), size_t(W) * H - 1);
            x = float(pix % W) + u(rng), y = float(pix / W) + u(rng);
        } else {
            x = u(rng) * W, y = u(rng) * H;
        }
        buf.insert(buf.end(), {x, y, 1 + std::sin(x * 0.05f) * std::cos(y * 0.03f),
                               1 + std::sin(x * 0.11f + y * 0.07f), u(rng) * 0.1f + 0.5f});
        if (buf.size() >= (5u << 16)) {
            std::fwrite(buf.data(), sizeof(float), buf.size(), stdout);
            buf.clear();
        }
    }
    std::fwrite(buf.data(), sizeof(float), buf.size(), stdout);
    return std::fflush(stdout) == 0 ? 0 : 1;
}
