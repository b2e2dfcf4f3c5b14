// Runs a fuzz target's LLVMFuzzerTestOneInput on files, as libFuzzer would
// replay them: every file named, and every file in every folder named
// (sorted).  The corpus and each regression input become a ctest test of
// the ordinary (and the sanitizer) build without libFuzzer.  As libFuzzer's
// -rss_limit_mb and -timeout in `make fuzz`, an input after which the peak
// memory is over HDRFILM_REPLAY_RSS_MB (default 1024), or that takes over
// 10 s, is a finding.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

int main(int argc, char** argv)
{
    namespace fs = std::filesystem;
    std::vector<fs::path> files;
    for (int i = 1; i < argc; ++i) {
        std::error_code ec;
        if (fs::is_directory(argv[i], ec)) {
            for (const auto& e : fs::directory_iterator(argv[i]))
                if (e.is_regular_file())
                    files.push_back(e.path());
        } else if (fs::is_regular_file(argv[i], ec)) {
            files.push_back(argv[i]);
        } else {
            std::fprintf(stderr, "replay: %s: no such file or folder\n", argv[i]);
            return 1;
        }
    }
    std::sort(files.begin(), files.end());
    const char* limit_env = std::getenv("HDRFILM_REPLAY_RSS_MB");
    const long limit_mb = limit_env ? std::atol(limit_env) : 1024;
    for (const auto& f : files) {
        std::ifstream in(f, std::ios::binary);
        std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
        const auto t0 = std::chrono::steady_clock::now();
        LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
        const double seconds
            = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (seconds > 10) {
            std::fprintf(stderr, "replay: %s: took %.1f s, over 10 s (a hang)\n", f.c_str(), seconds);
            return 1;
        }
        rusage use{};
        getrusage(RUSAGE_SELF, &use);  // ru_maxrss: the peak, in KiB
        if (use.ru_maxrss / 1024 > limit_mb) {
            std::fprintf(stderr, "replay: %s: peak memory %ld MiB, over %ld MiB\n",
                         f.c_str(), long(use.ru_maxrss / 1024), limit_mb);
            return 1;
        }
    }
    std::printf("replay: %zu inputs, no finding\n", files.size());
    return files.empty() ? 1 : 0;
}
