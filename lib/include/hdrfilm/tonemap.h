// Tone reproduction (hdrtonemap): pbrt's four operators and their best
// known peers.  The common model (docs/tonemap.md):
//
//  - relative luminance Yr = w . rgb, w the Y row of the image colour
//    space's RGB -> XYZ matrix (from the OCIO config); negative Yr counts as 0;
//  - absolute luminance Y = K Yr cd/m^2, K = scene_nits (683, pbrt's
//    luminous efficacy); the display's maximum Ldmax = display_nits (100);
//  - log-average exp(mean(ln(delta + Y))) over all pixels, delta = 1e-4 cd/m^2;
//  - every operator yields a per-pixel scale s multiplying all channels
//    (hue kept): out = rgb s, display-relative (1.0 = display white);
//    with saturation sat != 1, out_c = (c / Yr)^sat Yr s.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hdrfilm {

/// Relative luminance of an image, one float per pixel, negatives as 0.
struct Luminance {
    int width = 0, height = 0;
    std::vector<float> Yr;
    float at(int x, int y) const { return Yr[size_t(y) * width + x]; }
};

/// Yr = w . rgb of the first three channels of float `img` (NaN -> 0).
Luminance luminance(const OIIO::ImageBuf& img, const float w[3], int nthreads = 0);

/// The statistics the operators use, mergeable across frames (a shot).
/// Everything is in absolute luminance Y = K Yr, cd/m^2.
struct ToneStats {
    static constexpr double kDelta = 1e-4;  ///< log-average offset, cd/m^2
    // Fine histogram of log10 Y for percentiles: kBins bins over
    // [kLogLo, kLogHi), plus the zero (and underflow) count.
    static constexpr int kBins = 4000;
    static constexpr double kLogLo = -10, kLogHi = 10;

    int64_t count = 0;      ///< pixels
    double log_sum = 0;     ///< sum of ln(delta + Y)
    double ymin = 0, ymax = 0;  ///< min and max Y (positive pixels: ymin; 0 if none)
    int64_t zeros = 0;      ///< pixels with Y <= 0 or below the histogram
    std::vector<double> hist;  ///< kBins counts (empty until computed)
    /// ward97: histogram of ln Y of the foveal image over the same log10
    /// range, and its pixel count (empty unless wanted).
    std::vector<double> fovea_hist;
    int64_t fovea_count = 0;
    double fovea_min = 0, fovea_max = 0;

    double log_average() const;  ///< exp(log_sum / count), cd/m^2
    /// The P-th percentile of Y (0..100), from the histogram (within 1.2%).
    double percentile(double p) const;

    /// Adds `other` (count-weighted log-average, min of minima, max of
    /// maxima, summed histograms).
    void merge(const ToneStats& other);

    std::string to_json() const;
    bool from_json(const std::string& text, std::string& err);
};

/// One pass over `L`: count, log-average, min, max, histogram.
ToneStats compute_stats(const Luminance& L, double scene_nits, int nthreads = 0);

/// Adds the ward97 foveal histogram to `s`: `L` reduced so that one pixel
/// spans one degree of a `fov_degrees` wide view (box filter).
void add_fovea_stats(ToneStats& s, const Luminance& L, double scene_nits, double fov_degrees);

enum class ToneOp {
    Linear, MaxWhite, Contrast, HighContrast, Nonlinear,
    Reinhard02, Reinhard02Local, Drago03, Durand02, Ward97,
};
bool parse_tone_op(const std::string& s, ToneOp& op);
const char* tone_op_name(ToneOp op);
/// Operators whose scale depends only on the pixel's own Yr (and stats).
bool tone_op_is_global(ToneOp op);

/// How exactly the local operators evaluate their filters.
enum class Accuracy { Exact, Fast, Draft };

struct ToneParams {
    ToneOp op = ToneOp::Reinhard02;
    double scene_nits = 683;   ///< K
    double display_nits = 100; ///< Ldmax
    double saturation = 1;
    Accuracy accuracy = Accuracy::Fast;

    double exposure = 0;       ///< linear: stops
    double percentile = 100;   ///< maxwhite: 100 = the maximum
    double display_adaptation = -1;  ///< contrast: Yda (cd/m^2), < 0 = Ldmax / 2
    double white = -1;         ///< nonlinear, reinhard02: Yw / Lwhite, < 0 = default
    double key = 0.18;         ///< reinhard02: a
    double phi = 8, epsilon = 0.05;  ///< reinhard02-local
    double bias = 0.85;        ///< drago03
    double base_contrast = 5;  ///< durand02
    double sigma_space = 0.02; ///< durand02: fraction of max(width, height)
    double sigma_range = 0.4;  ///< durand02: log10 units
    double fov = 40;           ///< ward97: degrees across the image width
    bool human = false;        ///< ward97: human contrast-sensitivity ceiling
};

/// Whether the operator needs the foveal histogram.
inline bool tone_needs_fovea(ToneOp op) { return op == ToneOp::Ward97; }

/// The per-pixel scale (out = rgb * scale) of the operator, for luminance
/// `L` with statistics `s` (the frame's own, or a shot's).  Finite and
/// >= 0 for finite input.
std::vector<float> tone_scale(const Luminance& L, const ToneStats& s, const ToneParams& p,
                              int nthreads = 0);

/// Multiplies the first three channels of float `img` by `scale` (with the
/// saturation rule when saturation != 1); `L` is the image's luminance.
void apply_tone_scale(OIIO::ImageBuf& img, const Luminance& L, const std::vector<float>& scale,
                      double saturation, int nthreads = 0);

/// ImageBufAlgo-shaped: tone maps the first three channels of float `img`
/// in place with the luminance weights `w`; other channels are untouched.
void tonemap(OIIO::ImageBuf& img, const float w[3], const ToneStats& s, const ToneParams& p,
             int nthreads = 0);

// ---- building blocks, one file each under lib/tonemap/ -----------------

/// Gaussian blur of a w x h float plane, clamp-to-edge.  Exact: direct
/// separable convolution to 4 sigma in double; Fast: direct to 3 sigma for
/// sigma <= 2, else a recursive (IIR) Gaussian (Young & van Vliet 1995);
/// Draft: the same at half resolution for sigma > 4.
void gaussian_blur(const float* src, float* dst, int w, int h, double sigma, Accuracy acc,
                   int nthreads = 0);

/// Bilateral filter of a plane (durand02): Exact is the brute-force sum to
/// 3 sigma_s; Fast/Draft a bilateral grid (Paris & Durand 2006) with cells
/// of sigma_s / 2 (Fast) or sigma_s (Draft) and sigma_r / 2 (Fast) or sigma_r.
void bilateral(const float* src, float* dst, int w, int h, double sigma_s, double sigma_r,
               Accuracy acc, int nthreads = 0);

/// pbrt's capacity function C(Y) (highcontrast), Y in cd/m^2.
double pbrt_capacity(double Y);

/// Ward 1997's threshold-versus-intensity function: log10 of the just
/// noticeable luminance difference at adaptation luminance La cd/m^2.
double ward97_log_tvi(double La);

}  // namespace hdrfilm
