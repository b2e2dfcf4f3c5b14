// reinhard02 (Reinhard, Stark, Shirley & Ferwerda, "Photographic tone
// reproduction for digital images", SIGGRAPH 2002), global operator:
//   L = (a / Lbar) Yr,  Ld = L (1 + L / Lwhite^2) / (1 + L),  out = rgb Ld / Yr,
// Lbar the log-average of Yr, a the key (0.18), Lwhite by default the
// largest L (so the brightest pixel maps to 1).
#include "operators.h"

namespace hdrfilm::tmo {

void reinhard02(const Luminance& L, const ToneStats& s, const ToneParams& p, Scale& scale,
                int nthreads)
{
    const double k = p.reinhard02.key / (s.log_average() / p.common.scene_nits);  // a / Lbar
    const double Lwhite = p.reinhard02.white > 0 ? p.reinhard02.white : k * s.ymax / p.common.scene_nits;
    const double inv_w2 = Lwhite > 0 ? 1.0 / (Lwhite * Lwhite) : 0.0;
    // Ld / Yr = k (1 + L / Lwhite^2) / (1 + L): finite as Yr -> 0.
    map_global(L, scale, nthreads, [&](double Yr) {
        const double Lv = k * Yr;
        return k * (1 + Lv * inv_w2) / (1 + Lv);
    });
}

}  // namespace hdrfilm::tmo

namespace hdrfilm {
HDRFILM_TONE_OP(tonemap_reinhard02, ToneOp::Reinhard02, reinhard02, Reinhard02Params)
}  // namespace hdrfilm
