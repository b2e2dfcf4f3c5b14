// reinhard02-local (Reinhard et al. 2002, section 3, automatic dodging and
// burning): L = (a / Lbar) Yr; centre-surround responses
//   V1(s) = L * R(alpha1 s),  V2(s) = L * R(alpha2 s),  R a Gaussian of
//   sigma = alpha s / sqrt(2) (the paper's profile exp(-r^2 / (alpha s)^2)),
//   V(s) = (V1 - V2) / (2^phi a / s^2 + V1),
// at 8 scales s = 1.6^i (alpha1 = 0.35, alpha2 = 1.6 alpha1, so V2(s_i) is
// V1(s_{i+1})); s_max is the largest scale before |V| first reaches eps;
//   Ld = L / (1 + V1(s_max)),  out = rgb Ld / Yr.
#include "operators.h"

namespace hdrfilm::tmo {

void reinhard02_local(const Luminance& L, const ToneStats& s, const ToneParams& p, Scale& scale,
                      int nthreads)
{
    const int w = L.width, h = L.height;
    const size_t n = L.Yr.size();
    const double k = p.reinhard02_local.key / (s.log_average() / p.common.scene_nits);
    const double alpha1 = 0.35, ratio = 1.6;
    const int kScales = 8;
    std::vector<float> Ls(n);
    for (size_t i = 0; i < n; ++i)
        Ls[i] = float(k * L.Yr[i]);

    // prev = V1(s_{i-1}), cur = V1(s_i), next = V1(s_{i+1}) = V2(s_i).
    std::vector<float> prev(n), cur(n), next(n), chosen(n, -1.0f);
    auto sigma = [&](double s) { return alpha1 * s / std::sqrt(2.0); };
    gaussian_blur(Ls.data(), cur.data(), w, h, sigma(1), p.common.accuracy, nthreads);
    size_t remaining = n;
    double sc = 1;
    for (int i = 0; i < kScales && remaining > 0; ++i, sc *= ratio) {
        gaussian_blur(Ls.data(), next.data(), w, h, sigma(sc * ratio), p.common.accuracy, nthreads);
        const double bias = std::pow(2.0, p.reinhard02_local.phi) * p.reinhard02_local.key / (sc * sc);
        for (size_t j = 0; j < n; ++j) {
            if (chosen[j] >= 0)
                continue;
            const double V = (double(cur[j]) - next[j]) / (bias + cur[j]);
            if (std::abs(V) >= p.reinhard02_local.epsilon) {  // s_max is the scale before
                chosen[j] = std::max(0.0f, i == 0 ? cur[j] : prev[j]);
                --remaining;
            } else if (i == kScales - 1) {
                chosen[j] = std::max(0.0f, cur[j]);
                --remaining;
            }
        }
        std::swap(prev, cur);  // prev <- V1(s_i)
        std::swap(cur, next);  // cur  <- V1(s_{i+1})
    }
    scale.resize(n);
    for (size_t j = 0; j < n; ++j) {
        const double v = std::max(0.0, double(chosen[j]));
        const double sj = k / (1 + v);  // Ld / Yr
        scale[j] = std::isfinite(sj) ? float(sj) : 0.0f;
    }
    // A pixel without luminance: at most the scale of a grey of luminance
    // m = |Yr| adapted to itself (V1 = L = k m), k / (1 + k m).
    limit_dark(L, scale, [&](double m) { return k / (1 + k * m); });
}

}  // namespace hdrfilm::tmo

namespace hdrfilm {
HDRFILM_TONE_OP(tonemap_reinhard02_local, ToneOp::Reinhard02Local, reinhard02_local, Reinhard02LocalParams)
}  // namespace hdrfilm
