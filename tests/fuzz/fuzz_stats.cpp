// The statistics JSON of hdrtonemap (--stats-in / --stats-out,
// lib/tonemap/common.cpp).
#include "fuzz_util.h"
#include "hdrfilm/tonemap.h"

#include <cmath>

using namespace hdrfilm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    ToneStats s;
    std::string err;
    if (!s.from_json(std::string(reinterpret_cast<const char*>(data), size), err)) {
        FUZZ_CHECK(!err.empty() && err.find('\n') == std::string::npos);
        return 0;
    }
    // What is accepted is usable: finite figures, and it writes back to
    // the same statistics.
    FUZZ_CHECK(s.count > 0 && int(s.hist.size()) == ToneStats::kBins);
    for (double p : {0.0, 50.0, 99.9, 100.0})
        FUZZ_CHECK(std::isfinite(s.percentile(p)));
    ToneStats back;
    FUZZ_CHECK(back.from_json(s.to_json(), err));
    FUZZ_CHECK(back.count == s.count && back.log_sum == s.log_sum && back.hist == s.hist);
    FUZZ_CHECK(back.fovea_hist == s.fovea_hist && back.zeros == s.zeros);
    ToneStats m = s;
    m.merge(back);
    FUZZ_CHECK(m.count == 2 * s.count);
    return 0;
}
