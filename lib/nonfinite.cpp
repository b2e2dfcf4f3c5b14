#include "hdrfilm/nonfinite.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagebufalgo_util.h>

#include <atomic>
#include <cmath>

namespace hdrfilm {

using namespace OIIO;

int64_t count_nonfinite(const ImageBuf& img, int nthreads)
{
    std::atomic<int64_t> total{0};
    const int nch = img.nchannels();
    ImageBufAlgo::parallel_image(img.roi(), nthreads, [&](ROI roi) {
        int64_t n = 0;
        for (int y = roi.ybegin; y < roi.yend; ++y) {
            const float* p = static_cast<const float*>(img.pixeladdr(roi.xbegin, y, roi.zbegin));
            for (int x = roi.xbegin; x < roi.xend; ++x, p += nch) {
                bool bad = false;
                for (int c = 0; c < nch; ++c)
                    bad |= !std::isfinite(p[c]);
                n += bad;
            }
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
