// Internal: one function per operator, each in its own file, computing the
// per-pixel scale (out = rgb * scale) from the luminance and statistics.
#pragma once

#include "hdrfilm/tonemap.h"

#include <OpenImageIO/parallel.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace hdrfilm::tmo {

using Scale = std::vector<float>;

// Smallest luminance used as a divisor: scale = Ld(Y) / Y is evaluated at
// max(Y, kTiny), where every operator here has a finite limit.
inline constexpr double kTiny = 1e-30;

/// scale[i] = f(Yr[i]) for a global operator, in parallel; non-finite or
/// negative results become 0.  A template, so that f is inlined: no call
/// through a std::function for each pixel.
template <class F>
inline void map_global(const Luminance& L, Scale& scale, int nthreads, const F& f)
{
    scale.resize(L.Yr.size());
    OIIO::parallel_for_chunked(0, int64_t(L.Yr.size()), 1 << 16,
                               [&](int64_t b, int64_t e) {
                                   for (int64_t i = b; i < e; ++i) {
                                       double s = f(double(L.Yr[i]));
                                       scale[i] = std::isfinite(s) && s > 0
                                                      ? float(std::min(s, 3.0e38)) : 0.0f;
                                   }
                               },
                               OIIO::paropt(nthreads));
}

// The ImageBufAlgo-shaped public function of an operator: its own
// parameters, the common model, through the generic tonemap(dst, src, ...).
#define HDRFILM_TONE_OP(FN, OP, MEMBER, PARAMS)                                              \
    bool FN(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const PARAMS& p,                  \
            const ToneCommon& c, const float w[3], OIIO::ROI roi, int nthreads)               \
    {                                                                                        \
        ToneParams tp;                                                                       \
        tp.op = OP;                                                                          \
        tp.common = c;                                                                       \
        tp.MEMBER = p;                                                                       \
        return tonemap(dst, src, tp, w, nullptr, roi, nthreads);                             \
    }

void linear(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);
void maxwhite(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);
void contrast(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);
void highcontrast(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);
void nonlinear(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);
void reinhard02(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);
void reinhard02_local(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);
void drago03(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);
void durand02(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);
void ward97(const Luminance&, const ToneStats&, const ToneParams&, Scale&, int);

}  // namespace hdrfilm::tmo
