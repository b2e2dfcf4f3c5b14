// nonlinear (pbrt's NonLinearOp, a spatially uniform Reinhard-like curve):
//   out = rgb (1 + Yr / Yw^2) / (1 + Yr),
// Yw in relative units, by default (as pbrt) the log-average of Yr.
#include "operators.h"

namespace hdrfilm::tmo {

void nonlinear(const Luminance& L, const ToneStats& s, const ToneParams& p, Scale& scale,
               int nthreads)
{
    const double Yw = p.nonlinear.white > 0 ? p.nonlinear.white : s.log_average() / p.common.scene_nits;
    const double inv = 1.0 / (Yw * Yw);
    map_global(L, scale, nthreads, [&](double Yr) { return (1 + Yr * inv) / (1 + Yr); });
}

}  // namespace hdrfilm::tmo

namespace hdrfilm {
HDRFILM_TONE_OP(tonemap_nonlinear, ToneOp::Nonlinear, nonlinear, NonlinearParams)
}  // namespace hdrfilm
