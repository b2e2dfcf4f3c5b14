#include "hdrfilm/algo.h"

#include <OpenImageIO/imagebufalgo_util.h>

namespace hdrfilm {

using namespace OIIO;

bool prep(ImageBuf& dst, const ImageBuf& src, ROI& roi, int min_channels, const char* name,
          int flags)
{
    if (!src.initialized()) {
        dst.errorfmt("{}: no source image", name);
        return false;
    }
    const ImageSpec& s = src.spec();
    if (s.format != TypeFloat || !src.localpixels()) {
        dst.errorfmt("{}: needs float pixels in memory (has {})", name, s.format);
        return false;
    }
    if (s.nchannels < min_channels) {
        dst.errorfmt("{}: needs {} colour channels, has {}", name, min_channels, s.nchannels);
        return false;
    }
    roi = roi.defined() ? roi_intersection(roi, src.roi()) : src.roi();
    roi.chbegin = 0, roi.chend = s.nchannels;
    if (&dst == &src)
        return true;
    if ((flags & kPrepWritesAll) && roi == src.roi()) {
        const ImageSpec& d = dst.spec();
        if (!dst.initialized() || !dst.localpixels() || d.format != TypeFloat
            || dst.roi() != src.roi() || d.nchannels != s.nchannels)
            dst.reset(s, InitializePixels::No);  // kPrepWritesAll: the caller writes every pixel
        else
            dst.specmod() = s;  // the metadata; the pixels are all written
    } else {
        dst = src.copy(TypeFloat);
    }
    return true;
}

}  // namespace hdrfilm
