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

/// A scale as the operators store it: non-finite or negative -> 0.
inline float stored_scale(double s) { return std::isfinite(s) && s > 0 ? float(std::min(s, 3.0e38)) : 0.0f; }

/// The rule for pixels without luminance (Yr <= 0, docs/tonemap.md): the
/// scale of such a pixel is at most grey(m), the scale the operator gives a
/// grey pixel of luminance m.  Where Ld(Y) / Y has a finite limit at 0,
/// m = |Y|, the magnitude of its negative luminance: the pixel maps as its
/// mirror image -rgb would (continuous across Y = 0, and a property of the
/// scene, not of the colour space it is encoded in).  Where the limit is
/// infinite (Ld(0) > 0: ward97's Ldmin, durand02's base) nothing of the
/// luminance bounds rgb times it, and m = max |c|, its largest channel, so
/// that no channel leaves the display value m grey(m) of that grey
/// (Channels).  An operator whose scale does not depend on Y needs none of
/// this (grey(m) is its scale).
enum class Dark { Luminance, Channels };
template <class F>
inline void limit_dark(const Luminance& L, Scale& scale, const F& grey, Dark by = Dark::Luminance)
{
    const std::vector<float>& m = by == Dark::Channels ? L.dark_mag : L.dark_neg;
    for (size_t k = 0; k < L.dark.size(); ++k) {
        float& s = scale[size_t(L.dark[k])];
        s = std::min(s, stored_scale(grey(double(m[k]))));
    }
}

/// scale[i] = f(Yr[i]) for a global operator, in parallel; non-finite or
/// negative results become 0; pixels without luminance limited by f
/// (limit_dark, `dark`).  A template, so that f is inlined: no call through a
/// std::function for each pixel.
template <class F>
inline void map_global(const Luminance& L, Scale& scale, int nthreads, const F& f,
                       Dark dark = Dark::Luminance)
{
    scale.resize(L.Yr.size());
    OIIO::parallel_for_chunked(0, int64_t(L.Yr.size()), 1 << 16,
                               [&](int64_t b, int64_t e) {
                                   for (int64_t i = b; i < e; ++i) {
                                       scale[i] = stored_scale(f(double(L.Yr[i])));
                                   }
                               },
                               OIIO::paropt(nthreads));
    limit_dark(L, scale, f, dark);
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
