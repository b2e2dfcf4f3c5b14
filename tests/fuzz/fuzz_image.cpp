// Format detection and reading an image from memory, the path every tool's
// input takes (lib/imageio.cpp: detect_format, then OIIO's reader behind
// the checks hdrfilm makes first).
#include "fuzz_util.h"
#include "hdrfilm/imageio.h"

#include <OpenImageIO/imageio.h>

#include <cmath>

using namespace hdrfilm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    static const bool once = [] {
        OIIO::attribute("threads", 1);
        OIIO::attribute("exr_threads", 1);
        return true;
    }();
    (void)once;
    const std::string format = detect_format(data, size);
    std::vector<unsigned char> bytes(data, data + size);
    OIIO::ImageBuf img;
    std::string err;
    ReadOptions opt;
    opt.max_pixels = int64_t(1) << 20;  // small images only: speed, not safety
    if (!read_image_from_memory(bytes, img, err, opt)) {
        FUZZ_CHECK(!err.empty() && err.find('\n') == std::string::npos);
        return 0;
    }
    // What is read is float, within the limit, and has pixels in memory.
    FUZZ_CHECK(!format.empty());
    FUZZ_CHECK(img.spec().format == OIIO::TypeDesc::FLOAT);
    FUZZ_CHECK(int64_t(img.spec().image_pixels()) <= opt.max_pixels);
    FUZZ_CHECK(img.localpixels() != nullptr);
    return 0;
}
