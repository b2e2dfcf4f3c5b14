// durand02 (Durand & Dorsey, "Fast bilateral filtering for the display of
// high-dynamic-range images", SIGGRAPH 2002): in l = log10 luminance, the
// base B = bilateral(l) (sigma_s = 2% of the image size, sigma_r = 0.4),
// the detail D = l - B; the base is compressed to a contrast of
// base_contrast (5) and its maximum mapped to display white:
//   l_out = c (B - max B) + D,   c = log10(base_contrast) / (max B - min B).
// Luminance is taken as (delta + Y) / K, delta the log-average's offset, so
// that black pixels have a finite logarithm.
#include "operators.h"

namespace hdrfilm::tmo {

void durand02(const Luminance& L, const ToneStats&, const ToneParams& p, Scale& scale,
              int nthreads)
{
    const int w = L.width, h = L.height;
    const size_t n = L.Yr.size();
    const double off = ToneStats::kDelta / p.common.scene_nits;
    std::vector<float> l(n), base(n);
    for (size_t i = 0; i < n; ++i)
        l[i] = float(std::log10(off + L.Yr[i]));
    const double ss = std::max(0.5, p.durand02.sigma_space * std::max(w, h));
    bilateral(l.data(), base.data(), w, h, ss, p.durand02.sigma_range, p.common.accuracy, nthreads);
    float bmin = base[0], bmax = base[0];
    for (float b : base)
        bmin = std::min(bmin, b), bmax = std::max(bmax, b);
    const double range = double(bmax) - bmin;
    const double c = range > 0 ? std::log10(p.durand02.base_contrast) / range : 1.0;
    scale.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const double lout = c * (double(base[i]) - bmax) + (double(l[i]) - base[i]);
        const double sc = std::pow(10.0, lout) / (off + L.Yr[i]);
        scale[i] = std::isfinite(sc) ? float(std::min(sc, 3.0e38)) : 0.0f;
    }
    // A pixel without luminance is its own base there (B = log10(off), far
    // below its neighbours': the range kernel keeps them out), so its scale
    // is 10^(c (B - max B) - B): ~ 1/off.  Limited to that of a grey of
    // luminance max |c| without detail, B = l = log10(off + m): the base
    // curve, l_out = c (l - max B).
    limit_dark(L, scale, [&](double m) {
        return std::pow(10.0, c * (std::log10(off + m) - bmax)) / (off + m);
    }, Dark::Channels);
}

}  // namespace hdrfilm::tmo

namespace hdrfilm {
HDRFILM_TONE_OP(tonemap_durand02, ToneOp::Durand02, durand02, Durand02Params)
}  // namespace hdrfilm
