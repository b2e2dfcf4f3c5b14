// Frame patterns and --frames lists (lib/sequence.cpp).  The input is a
// pattern, a newline, and a --frames list.
#include "fuzz_util.h"
#include "hdrfilm/sequence.h"

using namespace hdrfilm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string in(reinterpret_cast<const char*>(data), size);
    const size_t nl = in.find('\n');
    const std::string pattern = in.substr(0, nl);
    const std::string spec = nl == std::string::npos ? in : in.substr(nl + 1);
    std::string err;

    std::vector<int> frames;
    if (parse_frames(spec, frames, err)) {
        FUZZ_CHECK(!frames.empty() && int64_t(frames.size()) <= kMaxFrames);
    } else {
        FUZZ_CHECK(!err.empty() && err.find('\n') == std::string::npos);
        frames = {0, 1, -1, 7, 1001, 2147483647, -2147483647 - 1};
    }

    FramePattern p;
    const bool has = has_frame_pattern(pattern);
    if (!parse_frame_pattern(pattern, p, err)) {
        FUZZ_CHECK(!err.empty() && err.find('\n') == std::string::npos);
        (void)frame_name(pattern, frames[0]);  // must not crash either
        return 0;
    }
    FUZZ_CHECK(has);
    // Every frame's name round-trips: frame_of finds the number frame_name wrote.
    for (size_t i = 0; i < frames.size() && i < 64; ++i) {
        const std::string name = frame_name(pattern, frames[i]);
        FUZZ_CHECK(name == frame_name(p, frames[i]));
        int back = 0;
        FUZZ_CHECK(frame_of(pattern, name, back) && back == frames[i]);
    }
    return 0;
}
