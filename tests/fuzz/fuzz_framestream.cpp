// The multi-frame stream framing (lib/framestream.cpp): OpenEXR and PFM
// frames found in a concatenation of files by their headers.
#include "fuzz_util.h"
#include "hdrfilm/framestream.h"

using namespace hdrfilm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    ReadOptions opt;
    opt.max_pixels = int64_t(1) << 22;
    FrameReader reader(fuzz::eof_fd(), std::string(reinterpret_cast<const char*>(data), size), opt);
    FrameBytes f;
    std::string err;
    int64_t end = 0;
    for (;;) {
        const int r = reader.next(f, err);
        if (r <= 0) {
            FUZZ_CHECK(r == 0 || (!err.empty() && err.find('\n') == std::string::npos));
            // The stream's frames and what is left tile the input exactly.
            FUZZ_CHECK(r != 0 || reader.position() == int64_t(size));
            FUZZ_CHECK(reader.next(f, err) == r);  // and it stays ended
            break;
        }
        // Each frame is the next bytes of the input, unchanged.
        FUZZ_CHECK(f.offset == end && !f.bytes.empty());
        FUZZ_CHECK(f.offset + int64_t(f.bytes.size()) <= int64_t(size));
        FUZZ_CHECK(std::equal(f.bytes.begin(), f.bytes.end(), data + f.offset));
        end = f.offset + int64_t(f.bytes.size());
        FUZZ_CHECK(reader.position() == end);
    }
    return 0;
}
