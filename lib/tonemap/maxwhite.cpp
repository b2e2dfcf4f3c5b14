// maxwhite (pbrt's MaxWhiteOp): s = Ldmax / max Y, i.e. out = rgb / max Yr,
// or the P-th percentile instead of the maximum (--percentile), so that one
// bright pixel does not darken the whole frame.
#include "operators.h"

namespace hdrfilm::tmo {

void maxwhite(const Luminance& L, const ToneStats& s, const ToneParams& p, Scale& scale, int)
{
    const double white = p.maxwhite.percentile >= 100 ? s.ymax : s.percentile(p.maxwhite.percentile);
    // An all-black frame stays black (scale 1 of 0), never Inf.
    const double k = white > 0 ? p.common.scene_nits / white : 1.0;
    scale.assign(L.Yr.size(), float(std::min(k, 3.0e38)));
}

}  // namespace hdrfilm::tmo

namespace hdrfilm {
HDRFILM_TONE_OP(tonemap_maxwhite, ToneOp::MaxWhite, maxwhite, MaxWhiteParams)
}  // namespace hdrfilm
