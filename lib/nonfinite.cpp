#include "hdrfilm/nonfinite.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagebufalgo_util.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace hdrfilm {

using namespace OIIO;

namespace {

// A float is NaN or Inf exactly when its exponent bits are all ones (IEEE
// 754 binary32).  Tested on the bits, the row's test is a branch-free OR
// the compiler vectorises; std::isfinite per value is not.
inline uint32_t nonfinite_bits(const float* p, size_t n)
{
    uint32_t any = 0;
    for (size_t i = 0; i < n; ++i) {
        uint32_t u;
        std::memcpy(&u, p + i, 4);
        any |= uint32_t((u & 0x7f800000u) == 0x7f800000u);
    }
    return any;
}

}  // namespace

int64_t count_nonfinite(const ImageBuf& img, int nthreads)
{
    std::atomic<int64_t> total{0};
    const int nch = img.nchannels();
    ImageBufAlgo::parallel_image(img.roi(), nthreads, [&](ROI roi) {
        int64_t n = 0;
        const size_t w = size_t(roi.width());
        for (int y = roi.ybegin; y < roi.yend; ++y) {
            const float* p = static_cast<const float*>(img.pixeladdr(roi.xbegin, y, roi.zbegin));
            // The common row has no NaN or Inf at all: one pass over its
            // values, and pixel by pixel only where that finds one.
            if (!nonfinite_bits(p, w * nch))
                continue;
            for (size_t x = 0; x < w; ++x, p += nch)
                n += nonfinite_bits(p, nch) != 0;
        }
        total += n;
    });
    return total;
}

int64_t repair_nonfinite(ImageBuf& img, Nonfinite policy, int nthreads)
{
    // One fast scan first: the common image has no NaN or Inf at all.
    int64_t bad = count_nonfinite(img, nthreads);
    if (bad == 0 || policy == Nonfinite::Keep || policy == Nonfinite::Error)
        return bad;
    // OIIO's NONFINITE_BOX3 is the 3x3 finite mean, NONFINITE_BLACK zero.
    // The source is a copy so that a fixed pixel never feeds its neighbour.
    ImageBuf src = img.copy(TypeFloat);
    ImageBufAlgo::fixNonFinite(img, src,
                               policy == Nonfinite::Fix ? ImageBufAlgo::NONFINITE_BOX3
                                                        : ImageBufAlgo::NONFINITE_BLACK,
                               nullptr, {}, nthreads);
    return bad;
}

}  // namespace hdrfilm
