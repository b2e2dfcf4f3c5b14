// contrast (Ward, "A contrast-based scalefactor for luminance display",
// Graphics Gems IV, 1994; pbrt's ContrastOp):
//   s = [(1.219 + Yda^0.4) / (1.219 + Ywa^0.4)]^2.5,  out = rgb s K / Ldmax,
// Ywa the log-average world luminance, Yda the display adaptation (Ldmax/2).
#include "operators.h"

namespace hdrfilm::tmo {

void contrast(const Luminance& L, const ToneStats& s, const ToneParams& p, Scale& scale, int)
{
    const double Yda = p.contrast.display_adaptation >= 0 ? p.contrast.display_adaptation
                                                      : p.common.display_nits / 2;
    const double Ywa = s.log_average();
    const double sf = std::pow((1.219 + std::pow(Yda, 0.4)) / (1.219 + std::pow(Ywa, 0.4)), 2.5);
    scale.assign(L.Yr.size(), float(sf * p.common.scene_nits / p.common.display_nits));
}

}  // namespace hdrfilm::tmo

namespace hdrfilm {
HDRFILM_TONE_OP(tonemap_contrast, ToneOp::Contrast, contrast, ContrastParams)
}  // namespace hdrfilm
