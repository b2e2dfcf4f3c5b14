// The text of number options (lib/options.cpp: every numeric option,
// --resolution) and --crop (lib/film.cpp).  The same input is given to each.
#include "fuzz_util.h"
#include "hdrfilm/film.h"
#include "hdrfilm/options.h"

#include <OpenImageIO/strutil.h>

#include <cmath>

using namespace hdrfilm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string text(reinterpret_cast<const char*>(data), size);
    double v = 0;
    if (parse_real(text, v))
        FUZZ_CHECK(std::isfinite(v));
    int64_t n = 0;
    if (parse_whole(text, n)) {
        // A whole number reads back from its own spelling.
        int64_t back = 0;
        FUZZ_CHECK(parse_whole(std::to_string(n), back) && back == n);
    }
    int w = 0, h = 0;
    if (parse_resolution(text, w, h)) {
        FUZZ_CHECK(w >= 1 && h >= 1);
        int w2 = 0, h2 = 0;
        FUZZ_CHECK(parse_resolution(std::to_string(w) + "x" + std::to_string(h), w2, h2));
        FUZZ_CHECK(w2 == w && h2 == h);
    }
    double crop[4] = {0, 1, 0, 1};
    std::string err;
    if (parse_crop(text, crop, err)) {
        FUZZ_CHECK(crop[0] >= 0 && crop[0] < crop[1] && crop[1] <= 1);
        FUZZ_CHECK(crop[2] >= 0 && crop[2] < crop[3] && crop[3] <= 1);
    } else {
        FUZZ_CHECK(!err.empty());
    }
    return 0;
}
