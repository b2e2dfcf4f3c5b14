// The display step of pbrt's imaging pipeline (hdrgamma): scene or display
// linear RGB -> display RGB, out-of-gamut handling, display encoding.
//
// Steps, in pbrt's order (pbrt-v1 Film::WriteImage / exrtotiff):
//   1. convert from the image's colour space to the display's linear RGB:
//      the view as OCIO defines it (its view transform, if any), then the
//      display colour space's curve undone;
//   2. bring out-of-gamut colours in (Gamut::Scale is pbrt's rule: if
//      max(r,g,b) > 1 divide all three by it, then set negatives to 0);
//   3. for HDR displays, scale display-relative 1.0 to --peak-nits;
//   4. encode for the display (the display colour space's curve).
// The display's linear RGB is found from the config (factor_display()),
// not from a table.  With nothing out of gamut the result is the single
// OCIO display/view transform (docs/color.md).
#pragma once

#include "hdrfilm/color.h"
#include "hdrfilm/curve_table.h"
#include "hdrfilm/names.h"

#include <OpenImageIO/imagebuf.h>

#include <string>

namespace hdrfilm {

enum class Gamut { Scale, Clip, None };

inline constexpr Name<Gamut> kGamuts[] = {
    {Gamut::Scale, "scale"}, {Gamut::Clip, "clip"}, {Gamut::None, "none"}};

struct DisplayParams {
    std::string display;  ///< OCIO display ("" = the config's default)
    std::string view;     ///< OCIO view of that display ("" = its default)
    std::string to;                ///< if set: convert to this colour space instead
    float gamma = 0;               ///< if > 0: Rec.709 primaries, out = in^(1/gamma)
    Gamut gamut = Gamut::Scale;
    /// Linear space with the display's primaries, where gamut is handled;
    /// "" = found from the display colour space (factor_display()).
    std::string display_linear;
    float peak_nits = 100;  ///< nits of display-relative 1.0 on HDR displays
    /// A luminance image (channels.h) is encoded as grey, R = G = B; true:
    /// written back as one channel (named as its Y), else as R, G, B.
    bool grey = false;
    OCIO::OptimizationFlags optimization = OCIO::OPTIMIZATION_DEFAULT;
    /// The encoding as its matrix and a table of its curves where OCIO's
    /// processor has that shape (curve_table.h); false: OCIO's processor.
    bool tabulate = true;

    bool operator==(const DisplayParams& o) const
    {
        return display == o.display && view == o.view && to == o.to && gamma == o.gamma
               && gamut == o.gamut && display_linear == o.display_linear && peak_nits == o.peak_nits
               && grey == o.grey && optimization == o.optimization && tabulate == o.tabulate;
    }
};

/// A display colour space as code = f(G * M * xyz): M a 3x3 matrix from
/// the config's CIE XYZ (ColorConfig::xyz()) to the display's linear RGB,
/// G >= 0 a gain common to the three channels (1, except for displays such
/// as HLG whose OOTF scales by a power of the luminance), f a curve per
/// channel.  Linear (1,1,1) is the white of luminance Y = 1: display white
/// on SDR displays, 100 nits on OCIO's HDR builtins.
struct DisplayFactors {
    double to_linear[9] = {};    ///< M, row-major
    double from_linear[9] = {};  ///< M^-1
    double code_one = 1;  ///< luminance of code (1,1,1): 1 on SDR, 100 on PQ, 10 on HLG
    /// How far one channel's code ramp decodes off its axis of M, or grey
    /// off (1,1,1): the largest such component relative to the ramp's own
    /// (floor 1e-3 * code_one), over 11 codes in [0, 1].
    double error = 0;
    /// How far decode(c) is from M^-1 (f^-1(c_0), f^-1(c_1), f^-1(c_2)) on
    /// an 11^3 grid of codes, relatively (G's share: 0 when G = 1).
    double separable_error = 0;
};

/// The tolerance on DisplayFactors::error below which a display counts as
/// a matrix and a curve.
inline constexpr double kFactorTolerance = 1e-3;

/// Factors `display_cs` by probing OCIO's processor from it to XYZ (the
/// decoding): code (1,0,0), (0,1,0), (0,0,1) decode to the directions of
/// the columns of M^-1, scaled so that they add up to the decoded white
/// and white has Y = 1; ramps of one channel and of grey check that the
/// primaries stay on their axes.  False and `err` if there is no XYZ, the
/// decoding fails, M is singular or the error exceeds kFactorTolerance
/// (then `f.error` says by how much).
bool factor_display(const ColorConfig& cfg, const std::string& display_cs,
                    DisplayFactors& f, std::string& err);

/// The display and view `p` names (p.display, p.view; "" = the config's
/// defaults), matched case-insensitively, as the config spells them: false
/// and `err` listing the config's if it has no such display, or the display
/// no such view.
bool find_display_view(const ColorConfig& cfg, const DisplayParams& p, std::string& display,
                       std::string& view, std::string& err);

/// A display pipeline built once for one source colour space, applied to
/// any number of pixels.
class DisplayPipeline {
public:
    bool build(const ColorConfig& cfg, const std::string& src_colorspace,
               const DisplayParams& p, std::string& err);

    /// In place, on the first three channels of float pixels (others,
    /// such as alpha, are untouched).  Finite in, finite out.
    void apply_rows(float* rows, int width, int nrows, int nch, int row_pixels = 0) const;

    /// The colour space the output is in (to tag it with).
    const std::string& output_colorspace() const { return m_out_cs; }
    /// A warning for the user (once), or "": the display could not be
    /// factored (then the gamut rule is off), or --peak-nits is ignored.
    const std::string& warning() const { return m_warning; }
    /// The display and view used (the config's defaults filled in).
    const std::string& display() const { return m_display; }
    const std::string& view() const { return m_view; }

    /// Whether the encoding runs as a curve table (curve_table.h), and the
    /// table's largest difference from OCIO on its probes.
    bool tabulated() const { return m_table.ok(); }
    double table_error() const { return m_table.error(); }

    /// Whether the last build() succeeded for this config, source colour
    /// space and parameters (a pipeline kept between frames is then used
    /// as it is: display_encode's `reuse`).
    bool built_for(const ColorConfig& cfg, const std::string& src_colorspace,
                   const DisplayParams& p) const
    {
        return m_built_config && m_built_config == cfg.config() && m_built_src == src_colorspace
               && m_built_params == p;
    }

private:
    bool build_processors(const ColorConfig& cfg, const std::string& src,
                          const DisplayParams& p, OCIO::ConstTransformRcPtr& encode,
                          std::string& err);

    OCIO::ConstCPUProcessorRcPtr m_to_linear, m_encode;
    CurveTable m_table;
    Gamut m_gamut = Gamut::None;
    float m_bound = 1;      // the gamut rule's 1.0, in display linear
    float m_scale = 1;      // peak-nits scale before the encoding
    float m_inv_gamma = 0;  // > 0: plain power law instead of m_encode
    std::string m_out_cs, m_warning, m_display, m_view;
    // What the last successful build() was for (built_for; no config
    // after a failed one).
    OCIO::ConstConfigRcPtr m_built_config;
    std::string m_built_src;
    DisplayParams m_built_params;
};

/// ImageBufAlgo-shaped (algo.h): `dst` = `src` display-encoded within
/// `roi`, tagged with the output colour space; `src_colorspace` is `src`'s.
/// Errors ("display_encode: unknown display ...", or view, or colour
/// space) on `dst`.  The pipeline's warning(), if any, in `*warning`.
/// A luminance image becomes R, G, B (or one grey channel, p.grey).
/// `reuse`, if given, is a pipeline kept between calls (the frames of a
/// stream): built here unless it is already built_for(cfg, src_colorspace,
/// p), and used as it is otherwise, so that a stream of frames in one
/// colour space builds its pipeline (OCIO's processors, the display's
/// factors, the curve table and its check) once.  The pixels are the same
/// either way.
bool display_encode(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const ColorConfig& cfg,
                    const std::string& src_colorspace, const DisplayParams& p,
                    OIIO::ROI roi = {}, int nthreads = 0, std::string* warning = nullptr,
                    DisplayPipeline* reuse = nullptr);

}  // namespace hdrfilm
