// drago03 (Drago, Myszkowski, Annen & Chiba, "Adaptive logarithmic mapping
// for displaying high contrast scenes", Eurographics 2003):
//   Ld = (Ldmax / 100) / log10(Lwmax + 1) * ln(Lw + 1) / ln(2 + 8 (Lw / Lwmax)^(ln b / ln 0.5)),
// with world luminance Lw normalised by the log-average (as the authors'
// and pfstmo's code do), bias b = 0.85, Ldmax = 100 cd/m^2.
#include "operators.h"

namespace hdrfilm::tmo {

void drago03(const Luminance& L, const ToneStats& s, const ToneParams& p, Scale& scale,
             int nthreads)
{
    const double avg = s.log_average() / p.common.scene_nits;  // relative units
    const double Lwmax = s.ymax / p.common.scene_nits / avg;
    const double divider = std::log10(Lwmax + 1);
    const double biasP = std::log(p.drago03.bias) / std::log(0.5);
    const double norm = (p.common.display_nits / 100) / (divider > 0 ? divider : 1);
    map_global(L, scale, nthreads, [&](double Yr) {
        const double Lw = std::max(Yr, kTiny) / avg;
        const double t = Lwmax > 0 ? std::pow(Lw / Lwmax, biasP) : 0;
        const double Ld = norm * std::log1p(Lw) / std::log(2 + 8 * t);
        return Ld / std::max(Yr, kTiny);
    });
}

}  // namespace hdrfilm::tmo

namespace hdrfilm {
HDRFILM_TONE_OP(tonemap_drago03, ToneOp::Drago03, drago03, Drago03Params)
}  // namespace hdrfilm
