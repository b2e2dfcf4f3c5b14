// ward97 (Ward Larson, Rushmeier & Piatko, "A visibility matching tone
// reproduction operator for high dynamic range scenes", IEEE TVCG 1997):
// histogram adjustment of the foveal image's log luminance (one pixel per
// degree of a --fov wide view), 100 bins between its min and max; the
// histogram is trimmed to a ceiling until under 2.5% is trimmed:
//   linear ceiling  f(b) <= T db / (ln Ldmax - ln Ldmin),
//   human (--human) f(b) <= dLt(Ld) / dLt(Lw) * T db / (ln Ldmax - ln Ldmin) * Lw / Ld,
// dLt the threshold-versus-intensity function; then
//   ln Ld = ln Ldmin + (ln Ldmax - ln Ldmin) P(ln Lw),
// P the cumulative trimmed histogram.  Ldmin = Ldmax / 100.  A scene whose
// range fits the display is mapped linearly, its maximum to Ldmax.
#include "operators.h"

namespace hdrfilm {

double ward97_log_tvi(double La)
{
    const double l = std::log10(std::max(La, 1e-30));
    if (l < -3.94)
        return -2.86;
    if (l < -1.44)
        return std::pow(0.405 * l + 1.6, 2.18) - 2.86;
    if (l < -0.0184)
        return l - 0.395;
    if (l < 1.9)
        return std::pow(0.249 * l + 0.65, 2.7) - 0.72;
    return l - 1.255;
}

namespace tmo {

void ward97(const Luminance& L, const ToneStats& st, const ToneParams& p, Scale& scale,
            int nthreads)
{
    ToneStats s = st;
    if (s.fovea_hist.empty())
        add_fovea_stats(s, L, p.common.scene_nits, p.ward97.fov);
    const double K = p.common.scene_nits, Ldmax = p.common.display_nits, Ldmin = Ldmax / 100;
    const double lo = std::log(std::max(s.fovea_min, ToneStats::kDelta));
    const double hi = std::log(std::max(s.fovea_max, ToneStats::kDelta));
    const double drange = std::log(Ldmax / Ldmin);

    if (!(hi - lo > drange)) {  // fits the display: linear
        const double k = s.ymax > 0 ? Ldmax / s.ymax * K / Ldmax : 1.0;
        map_global(L, scale, nthreads, [&](double) { return k; });
        return;
    }
    // Rebin the fine log10 histogram into 100 bins over [lo, hi] (ln units).
    const int nb = 100;
    const double db = (hi - lo) / nb;
    std::vector<double> f(nb, 0.0);
    const double step = (ToneStats::kLogHi - ToneStats::kLogLo) / ToneStats::kBins;
    for (int i = 0; i < ToneStats::kBins; ++i) {
        if (s.fovea_hist[i] <= 0)
            continue;
        const double b = (ToneStats::kLogLo + (i + 0.5) * step) * std::log(10.0);
        const int j = std::clamp(int((b - lo) / db), 0, nb - 1);
        f[j] += s.fovea_hist[i];
    }
    auto cumulative = [&](std::vector<double>& P) {
        P.assign(nb + 1, 0.0);
        for (int i = 0; i < nb; ++i)
            P[i + 1] = P[i] + f[i];
        const double T = P[nb];
        for (double& v : P)
            v = T > 0 ? v / T : 0;
    };
    const double T0 = std::accumulate(f.begin(), f.end(), 0.0);
    const double tolerance = 0.025 * T0;
    std::vector<double> P;
    for (int iter = 0; iter < 100; ++iter) {
        const double T = std::accumulate(f.begin(), f.end(), 0.0);
        if (T < tolerance)
            break;
        cumulative(P);
        double trimmed = 0;
        for (int i = 0; i < nb; ++i) {
            double ceiling = T * db / drange;
            if (p.ward97.human) {
                const double Lw = std::exp(lo + (i + 0.5) * db);
                const double Pi = 0.5 * (P[i] + P[i + 1]);
                const double Ld = std::exp(std::log(Ldmin) + drange * Pi);
                ceiling *= std::pow(10.0, ward97_log_tvi(Ld) - ward97_log_tvi(Lw)) * Lw / Ld;
            }
            if (f[i] > ceiling) {
                trimmed += f[i] - ceiling;
                f[i] = ceiling;
            }
        }
        if (trimmed <= tolerance)
            break;
    }
    cumulative(P);
    map_global(L, scale, nthreads, [&](double Yr) {
        const double Lw = K * std::max(Yr, kTiny);
        const double t = std::clamp((std::log(Lw) - lo) / db, 0.0, double(nb));
        const int i = std::min(int(t), nb - 1);
        const double Pw = P[i] + (t - i) * (P[i + 1] - P[i]);
        const double Ld = std::exp(std::log(Ldmin) + drange * Pw);
        return (Ld / Ldmax) / std::max(Yr, kTiny);
    }, Dark::Channels);  // Ld(0) = Ldmin > 0
}

}  // namespace tmo
HDRFILM_TONE_OP(tonemap_ward97, ToneOp::Ward97, ward97, Ward97Params)

}  // namespace hdrfilm
