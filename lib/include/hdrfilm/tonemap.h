// Tone reproduction (hdrtonemap): pbrt's four operators and their best
// known peers.  The common model (docs/tonemap.md):
//
//  - relative luminance Yr = w . rgb, w the Y row of the image colour
//    space's RGB -> XYZ matrix (from the OCIO config), or a luminance
//    image's Y itself (channels.h); negative Yr counts as 0;
//  - absolute luminance Y = K Yr cd/m^2, K = scene_nits (683, pbrt's
//    luminous efficacy); the display's maximum Ldmax = display_nits (100);
//  - log-average exp(mean(ln(delta + Y))) over all pixels, delta = 1e-4 cd/m^2;
//  - every operator yields a per-pixel scale s multiplying all channels
//    (hue kept): out = rgb s, display-relative (1.0 = display white);
//    with saturation sat != 1, out_c = (c / Yr)^sat Yr s.
#pragma once

#include "hdrfilm/names.h"

#include <OpenImageIO/imagebuf.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hdrfilm {

/// Relative luminance of an image, one float per pixel, negatives as 0.
struct Luminance {
    int width = 0, height = 0;
    std::vector<float> Yr;
    /// The pixels whose Yr is <= 0 (stored as 0) while a colour channel is
    /// not: their indices into Yr, their luminance's magnitude |w . rgb|
    /// and their largest channel magnitude max |c|, which limit their scale
    /// (docs/tonemap.md, "Pixels without luminance"); few in a frame
    /// (out-of-gamut colour, a filter's ringing), none in most.
    std::vector<int64_t> dark;
    std::vector<float> dark_neg, dark_mag;
    float at(int x, int y) const { return Yr[size_t(y) * width + x]; }
};

/// Yr = w . rgb of the first three channels of float `img` (NaN -> 0), or
/// of a luminance image (channels.h) its Y.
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
    /// Reads a statistics file; refuses one whose members are malformed or
    /// contradict each other (consistent()), with a one-line reason.
    bool from_json(const std::string& text, std::string& err);
    /// The members agree with what they mean: the bins and zeros sum to
    /// count, log_sum / count is a mean of ln(kDelta + Y) for Y in [0, max],
    /// min <= max, min and max in the lowest and highest occupied bins;
    /// false with the reason in `err`.
    bool consistent(std::string& err) const;
};

/// Temporal adaptation over a stream of frames (hdrtonemap --adapt-frames,
/// lib/tonemap/adapt.cpp): the statistics used for frame i are an
/// exponential moving average, time constant `frames`, of the frames' own
/// statistics up to i (Krawczyk et al. 2005), in the log domain, starting
/// from frame 1's own; the log-average, minimum, maximum, black share and
/// every percentile alike.
class ToneAdaptation {
public:
    explicit ToneAdaptation(double frames);
    /// The adapted statistics for the next frame, given its own.
    ToneStats next(const ToneStats& own);

private:
    double m_alpha;
    bool m_first = true;
    double m_mean_ln = 0, m_ln_min = 0, m_ln_max = 0, m_zero_share = 0;
    double m_ln_fmin = 0, m_ln_fmax = 0;
    std::vector<double> m_q, m_fq;  // quantiles of log10 Y: the image's, the fovea's
};

/// One pass over `L`: count, log-average, min, max and, when `histogram`,
/// the histogram of log10 Y and its count of black pixels (`zeros`).
/// Without it `hist` is empty and `zeros` 0: the percentiles are then
/// unknown, which only maxwhite's --percentile, --stats-out and the JSON
/// need (tone_needs_histogram).
ToneStats compute_stats(const Luminance& L, double scene_nits, int nthreads = 0,
                        bool histogram = true);

/// Adds the ward97 foveal histogram to `s`: `L` reduced so that one pixel
/// spans one degree of a `fov_degrees` wide view (box filter).
void add_fovea_stats(ToneStats& s, const Luminance& L, double scene_nits, double fov_degrees);

enum class ToneOp {
    Linear, MaxWhite, Contrast, HighContrast, Nonlinear,
    Reinhard02, Reinhard02Local, Drago03, Durand02, Ward97,
};
/// The operators' names, as hdrtonemap --op takes them.
inline constexpr Name<ToneOp> kToneOps[] = {
    {ToneOp::Linear, "linear"},           {ToneOp::MaxWhite, "maxwhite"},
    {ToneOp::Contrast, "contrast"},       {ToneOp::HighContrast, "highcontrast"},
    {ToneOp::Nonlinear, "nonlinear"},     {ToneOp::Reinhard02, "reinhard02"},
    {ToneOp::Reinhard02Local, "reinhard02-local"}, {ToneOp::Drago03, "drago03"},
    {ToneOp::Durand02, "durand02"},       {ToneOp::Ward97, "ward97"},
};
inline const char* tone_op_name(ToneOp op) { return name_of(kToneOps, op); }
/// Operators whose scale depends only on the pixel's own Yr (and stats).
bool tone_op_is_global(ToneOp op);
/// The float copies of a frame hdrtonemap's work with `op` holds at its
/// peak (the input included): what --max-memory weighs (Tool::set_frame_copies).
double tone_frame_copies(ToneOp op);

/// How exactly the local operators evaluate their filters.
enum class Accuracy { Exact, Fast, Draft };
inline constexpr Name<Accuracy> kAccuracies[] = {
    {Accuracy::Exact, "exact"}, {Accuracy::Fast, "fast"}, {Accuracy::Draft, "draft"}};

/// What every operator shares: the common model's constants.
struct ToneCommon {
    double scene_nits = 683;   ///< K, pbrt's luminous efficacy
    double display_nits = 100; ///< Ldmax, pbrt's maxDisplayY
    double saturation = 1;     ///< C_out = (C_in / Y_in)^s Y_out
    Accuracy accuracy = Accuracy::Fast;  ///< the local operators' filters
};

// Each operator's parameters, with its paper's (or pbrt's) defaults.
struct LinearParams { double exposure = 0; };            ///< stops
struct MaxWhiteParams { double percentile = 100; };      ///< 100 = the maximum
struct ContrastParams { double display_adaptation = -1; };  ///< Yda cd/m^2; < 0 = Ldmax / 2
struct HighContrastParams {};                            ///< pbrt's has none
struct NonlinearParams { double white = -1; };           ///< Yw (relative); < 0 = log-average
struct Reinhard02Params {
    double key = 0.18;   ///< a
    double white = -1;   ///< Lwhite; < 0 = the largest L
};
struct Reinhard02LocalParams {
    double key = 0.18, phi = 8, epsilon = 0.05;
};
struct Drago03Params { double bias = 0.85; };
struct Durand02Params {
    double base_contrast = 5;
    double sigma_space = 0.02;  ///< fraction of max(width, height)
    double sigma_range = 0.4;   ///< log10 units
};
struct Ward97Params {
    double fov = 40;     ///< degrees across the image width
    bool human = false;  ///< the human contrast-sensitivity ceiling
};

/// An operator and all parameters (what hdrtonemap's options fill in).
struct ToneParams {
    ToneOp op = ToneOp::Reinhard02;
    ToneCommon common;
    LinearParams linear;
    MaxWhiteParams maxwhite;
    ContrastParams contrast;
    HighContrastParams highcontrast;
    NonlinearParams nonlinear;
    Reinhard02Params reinhard02;
    Reinhard02LocalParams reinhard02_local;
    Drago03Params drago03;
    Durand02Params durand02;
    Ward97Params ward97;
};

/// Whether the operator needs the foveal histogram.
inline bool tone_needs_fovea(ToneOp op) { return op == ToneOp::Ward97; }
/// Whether the operator reads a percentile of the statistics (so needs
/// their histogram): maxwhite below its 100th.
inline bool tone_needs_histogram(const ToneParams& p)
{
    return p.op == ToneOp::MaxWhite && p.maxwhite.percentile < 100;
}

/// The statistics of a shot's frames (lib/tonemap/shot.cpp), as hdrtonemap's
/// options ask: the shot's merged files (--stats-in, patterns allowed), each
/// frame's own, or adapted over the stream (--adapt-frames); and what
/// --stats-out writes: one file per frame for a pattern, else the run's
/// statistics merged, at finish().
class ShotStats {
public:
    /// False with `bad` (a file, or "" for a usage error) and `err`.
    bool open(const ToneParams& p, const std::vector<std::string>& stats_in,
              const std::vector<int>& frames, double adapt_frames, const std::string& stats_out,
              std::string& bad, std::string& err);
    /// The statistics to map frame `number` (`img`, weights `w`) with.
    /// `L` receives the frame's luminance when it was computed (else it is
    /// left empty), for tonemap() to reuse.
    bool frame(const OIIO::ImageBuf& img, const float w[3], int number, bool verbose,
               ToneStats& out, Luminance& L, std::string& bad, std::string& err,
               int nthreads = 0);
    bool finish(std::string& bad, std::string& err);
    /// --stats-in's merged statistics.
    const ToneStats& shot() const { return m_shot; }

private:
    ToneParams m_p;
    ToneStats m_shot, m_run;
    bool m_have_shot = false;
    double m_adapt = 0;
    std::string m_out;
    ToneAdaptation m_adaptation{1};
};

/// The per-pixel scale (out = rgb * scale) of the operator, for luminance
/// `L` with statistics `s` (the frame's own, or a shot's).  Finite and
/// >= 0 for finite input.
std::vector<float> tone_scale(const Luminance& L, const ToneStats& s, const ToneParams& p,
                              int nthreads = 0);

/// Multiplies the first three channels of float `img` by `scale` (with the
/// saturation rule when saturation != 1); `L` is the image's luminance.
void apply_tone_scale(OIIO::ImageBuf& img, const Luminance& L, const std::vector<float>& scale,
                      double saturation, int nthreads = 0);

/// The statistics mapping `img` by `p.op` uses: its luminance (weights
/// `w`) through compute_stats, plus the histogram and the foveal histogram
/// when `all` (a statistics file that must serve every operator) or the
/// operator needs them.
/// `L`, if given, receives the luminance (for tonemap() to reuse).
ToneStats frame_stats(const OIIO::ImageBuf& img, const float w[3], const ToneParams& p,
                      bool all, int nthreads = 0, Luminance* L = nullptr);

/// Statistics files (JSON, ToneStats::to_json): `paths` read and merged
/// into `s` (a shot); false with `bad` the file and `err` the reason.
bool read_stats(const std::vector<std::string>& paths, ToneStats& s, std::string& bad,
                std::string& err);
/// Writes `s` to `path` atomically (imageio's write_file_atomic).
bool write_stats(const std::string& path, const ToneStats& s, std::string& err);
/// The -v line of a frame mapped by `p.op` with `s` (weights `w`): the
/// operator, pixels, log-average, range, key and luminance weights.
std::string describe_stats(const ToneParams& p, const ToneStats& s, const float w[3]);

/// ImageBufAlgo-shaped (algo.h): `dst` = `src` tone mapped by `p.op` within
/// `roi` (statistics from that region unless `stats` is given).  `w`: the
/// luminance weights of `src`'s colour space (ColorConfig::luminance_weights).
/// Errors: "tonemap: ..." on `dst`.  `L`, if given, is `src`'s luminance
/// over the whole image (luminance(src, w)), saving a pass.
bool tonemap(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const ToneParams& p,
             const float w[3], const ToneStats* stats = nullptr, OIIO::ROI roi = {},
             int nthreads = 0, const Luminance* L = nullptr);

// One ImageBufAlgo-shaped function per operator (lib/tonemap/<name>.cpp).
bool tonemap_linear(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const LinearParams& p,
                    const ToneCommon& c, const float w[3], OIIO::ROI roi = {}, int nthreads = 0);
bool tonemap_maxwhite(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const MaxWhiteParams& p,
                      const ToneCommon& c, const float w[3], OIIO::ROI roi = {}, int nthreads = 0);
bool tonemap_contrast(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const ContrastParams& p,
                      const ToneCommon& c, const float w[3], OIIO::ROI roi = {}, int nthreads = 0);
bool tonemap_highcontrast(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src,
                          const HighContrastParams& p, const ToneCommon& c, const float w[3],
                          OIIO::ROI roi = {}, int nthreads = 0);
bool tonemap_nonlinear(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const NonlinearParams& p,
                       const ToneCommon& c, const float w[3], OIIO::ROI roi = {}, int nthreads = 0);
bool tonemap_reinhard02(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const Reinhard02Params& p,
                        const ToneCommon& c, const float w[3], OIIO::ROI roi = {}, int nthreads = 0);
bool tonemap_reinhard02_local(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src,
                              const Reinhard02LocalParams& p, const ToneCommon& c, const float w[3],
                              OIIO::ROI roi = {}, int nthreads = 0);
bool tonemap_drago03(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const Drago03Params& p,
                     const ToneCommon& c, const float w[3], OIIO::ROI roi = {}, int nthreads = 0);
bool tonemap_durand02(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const Durand02Params& p,
                      const ToneCommon& c, const float w[3], OIIO::ROI roi = {}, int nthreads = 0);
bool tonemap_ward97(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const Ward97Params& p,
                    const ToneCommon& c, const float w[3], OIIO::ROI roi = {}, int nthreads = 0);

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
