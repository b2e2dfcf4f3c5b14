// The display step of pbrt's imaging pipeline (hdrgamma): scene or display
// linear RGB -> display RGB, out-of-gamut handling, display encoding.
//
// Steps, in pbrt's order (pbrt-v1 Film::WriteImage / exrtotiff):
//   1. convert from the image's colour space to the display's linear RGB
//      (an OCIO processor, a 3x3 matrix for the spaces hdrfilm ships);
//   2. bring out-of-gamut colours in (Gamut::Scale is pbrt's rule: if
//      max(r,g,b) > 1 divide all three by it, then set negatives to 0);
//   3. for HDR displays, scale display-relative 1.0 to --peak-nits;
//   4. encode for the display (an OCIO display/view processor).
// With nothing out of gamut the result is the single OCIO display transform.
#pragma once

#include "hdrfilm/color.h"
#include "hdrfilm/names.h"

#include <OpenImageIO/imagebuf.h>

#include <string>

namespace hdrfilm {

enum class Gamut { Scale, Clip, None };

inline constexpr Name<Gamut> kGamuts[] = {
    {Gamut::Scale, "scale"}, {Gamut::Clip, "clip"}, {Gamut::None, "none"}};

struct DisplayParams {
    std::string display = "sRGB";  ///< OCIO display
    std::string view = "Standard";  ///< OCIO view of that display
    std::string to;                ///< if set: convert to this colour space instead
    float gamma = 0;               ///< if > 0: Rec.709 primaries, out = in^(1/gamma)
    Gamut gamut = Gamut::Scale;
    /// Linear space with the display's primaries, where gamut is handled;
    /// "" = known_display_linear(display).
    std::string display_linear;
    float peak_nits = 100;  ///< nits of display-relative 1.0 on HDR displays
    OCIO::OptimizationFlags optimization = OCIO::OPTIMIZATION_DEFAULT;
};

/// The linear space with the primaries of one of the displays in hdrfilm's
/// config ("sRGB" -> "lin_rec709", "Rec.2100-PQ" -> "lin_rec2020", ...),
/// or "" for a display it does not know.
std::string known_display_linear(const std::string& display);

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

private:
    OCIO::ConstCPUProcessorRcPtr m_to_linear, m_encode;
    Gamut m_gamut = Gamut::None;
    float m_scale = 1;      // peak-nits scale before the encoding
    float m_inv_gamma = 0;  // > 0: plain power law instead of m_encode
    std::string m_out_cs;
};

/// ImageBufAlgo-shaped (algo.h): `dst` = `src` display-encoded within
/// `roi`, tagged with the output colour space; `src_colorspace` is `src`'s.
/// Errors ("display_encode: unknown display ...", or view, or colour
/// space) on `dst`.
bool display_encode(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const ColorConfig& cfg,
                    const std::string& src_colorspace, const DisplayParams& p,
                    OIIO::ROI roi = {}, int nthreads = 0);

}  // namespace hdrfilm
