// highcontrast (pbrt-v1's HighContrastOp, after Ashikhmin, "A tone mapping
// algorithm for high contrast images", EGWR 2002): local adaptation through
// pbrt's capacity function.
//   C(Y) = Y / 0.0014                          Y < 0.0034
//        = 2.4483 + log10(Y / 0.0034) / 0.4027 Y < 1
//        = 16.563 + (Y - 1) / 0.4027           Y < 7.2444
//        = 32.0693 + log10(Y / 7.2444) / 0.0556
//   T(Y) = Ldmax (C(Y) - C(Ymin)) / (C(Ymax) - C(Ymin)),   s = T(Ya) / Ya,
// Ya the local adaptation luminance: for widths w = 1, 2, ... 32 pixels, the
// local contrast lc = |(B_w - B_2w) / B_w| of blurs B (Gaussian, sigma = w/2)
// is checked against 0.5; where it is first exceeded, Ya is B at the width
// interpolated between the previous width and this one, as pbrt does (the
// pixel itself at width 0); if never, Ya = B_32.
#include "operators.h"

#include <OpenImageIO/parallel.h>

namespace hdrfilm {

double pbrt_capacity(double Y)
{
    if (Y < 0.0034)
        return Y / 0.0014;
    if (Y < 1)
        return 2.4483 + std::log10(Y / 0.0034) / 0.4027;
    if (Y < 7.2444)
        return 16.563 + (Y - 1) / 0.4027;
    return 32.0693 + std::log10(Y / 7.2444) / 0.0556;
}

namespace tmo {

void highcontrast(const Luminance& L, const ToneStats& s, const ToneParams& p, Scale& scale,
                  int nthreads)
{
    const int w = L.width, h = L.height;
    const size_t n = L.Yr.size();
    const double K = p.common.scene_nits, Ldmax = p.common.display_nits;
    std::vector<float> Y(n);
    for (size_t i = 0; i < n; ++i)
        Y[i] = float(K * L.Yr[i]);
    const double Cmin = pbrt_capacity(s.ymin), Cmax = pbrt_capacity(s.ymax);
    const double Crange = Cmax - Cmin;

    const float kMaxContrast = 0.5f;
    // A pixel's adaptation luminance, once found, goes where its previous
    // blur was kept (no longer needed), and prev_lc < 0 marks it found:
    // one plane fewer than a separate Ya (lc itself is never negative).
    std::vector<float> prev_lc(n, 0.0f), prev_b(Y), b0(n), b1(n);
    auto found = [&](size_t i) { return prev_lc[i] < 0; };
    size_t remaining = n;
    for (int width = 1; width <= 32 && remaining > 0; ++width) {
        gaussian_blur(Y.data(), b0.data(), w, h, 0.5 * width, p.common.accuracy, nthreads);
        if (width == 32) {
            for (size_t i = 0; i < n; ++i)
                if (!found(i))
                    prev_b[i] = b0[i], prev_lc[i] = -1;
            break;
        }
        gaussian_blur(Y.data(), b1.data(), w, h, 0.5 * 2 * width, p.common.accuracy, nthreads);
        size_t done = 0;
        for (size_t i = 0; i < n; ++i) {
            if (found(i))
                continue;
            const float bw = b0[i];
            const float lc = bw > 0 ? std::abs((bw - b1[i]) / bw) : 0.0f;
            if (lc > kMaxContrast) {
                const float t = (kMaxContrast - prev_lc[i]) / (lc - prev_lc[i]);
                prev_b[i] = std::max(0.0f, prev_b[i] + t * (bw - prev_b[i]));
                prev_lc[i] = -1;
                ++done;
            } else {
                prev_lc[i] = lc;
                prev_b[i] = bw;
            }
        }
        remaining -= done;
    }
    const std::vector<float>& Ya = prev_b;
    b0 = {}, b1 = {}, Y = {};
    scale.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const double ya = std::max(double(Ya[i]), kTiny);
        // A flat image (Ymax = Ymin) has no range to map: mid-display.
        const double T = Crange > 0 ? Ldmax * (pbrt_capacity(ya) - Cmin) / Crange : Ldmax / 2;
        const double sc = std::max(0.0, T / ya) * K / Ldmax;
        scale[i] = std::isfinite(sc) ? float(std::min(sc, 3.0e38)) : 0.0f;
    }
    // A pixel without luminance: at most the scale of a grey of luminance
    // m = |Y| adapted to itself (Ya = K m).
    limit_dark(L, scale, [&](double m) {
        const double ya = std::max(K * m, kTiny);
        const double T = Crange > 0 ? Ldmax * (pbrt_capacity(ya) - Cmin) / Crange : Ldmax / 2;
        return std::max(0.0, T / ya) * K / Ldmax;
    });
}

}  // namespace tmo
HDRFILM_TONE_OP(tonemap_highcontrast, ToneOp::HighContrast, highcontrast, HighContrastParams)

}  // namespace hdrfilm
