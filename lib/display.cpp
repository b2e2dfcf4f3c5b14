#include "hdrfilm/display.h"

#include "hdrfilm/algo.h"

#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace hdrfilm {

using namespace OIIO;

std::string known_display_linear(const std::string& display)
{
    static const struct { const char* display; const char* linear; } table[] = {
        {"sRGB", "lin_rec709"},       {"Rec.1886", "lin_rec709"},
        {"G2.2-Rec.709", "lin_rec709"}, {"Display-P3", "lin_p3d65"},
        {"P3-D65", "lin_p3d65"},      {"Rec.2100-PQ", "lin_rec2020"},
        {"Rec.2100-HLG", "lin_rec2020"},
    };
    for (const auto& t : table)
        if (Strutil::iequals(display, t.display))
            return t.linear;
    return "";
}

bool DisplayPipeline::build(const ColorConfig& cfg, const std::string& src,
                            const DisplayParams& p, std::string& err)
{
    auto config = cfg.config();
    m_gamut = p.gamut;
    m_scale = 1;
    m_inv_gamma = 0;
    m_encode.reset();
    m_to_linear.reset();

    if (p.gamma > 0) {  // pbrt's plain power law on Rec.709 primaries
        std::string lin = cfg.find("lin_rec709");
        if (lin.empty())
            lin = cfg.find("scene_linear");
        m_to_linear = cfg.processor(src, lin, err, p.optimization);
        m_inv_gamma = 1.0f / p.gamma;
        m_out_cs = Strutil::fmt::format("Gamma{:g}", p.gamma);
        return m_to_linear != nullptr;
    }
    if (!p.to.empty()) {
        m_to_linear = cfg.processor(src, p.to, err, p.optimization);
        m_out_cs = cfg.find(p.to);
        return m_to_linear != nullptr;
    }

    // The display, with a case-insensitive match of its name.
    std::string display;
    for (int i = 0; i < config->getNumDisplays(); ++i)
        if (Strutil::iequals(config->getDisplay(i), p.display))
            display = config->getDisplay(i);
    if (display.empty()) {
        std::vector<std::string> names;
        for (int i = 0; i < config->getNumDisplays(); ++i)
            names.emplace_back(config->getDisplay(i));
        err = "unknown display '" + p.display + "' (the config has: "
              + Strutil::join(names, ", ") + ")";
        return false;
    }
    std::string view;
    for (int i = 0; i < config->getNumViews(display.c_str()); ++i)
        if (Strutil::iequals(config->getView(display.c_str(), i), p.view))
            view = config->getView(display.c_str(), i);
    if (view.empty()) {
        err = "display '" + display + "' has no view '" + p.view + "'";
        return false;
    }
    const char* out_cs = config->getDisplayViewColorSpaceName(display.c_str(), view.c_str());
    m_out_cs = out_cs ? out_cs : "";
    if (auto cs = config->getColorSpace(m_out_cs.c_str()))
        if (Strutil::iequals(cs->getEncoding(), "hdr-video"))
            m_scale = p.peak_nits / 100.0f;  // the builtins map 1.0 to 100 nits

    std::string lin = p.display_linear.empty() ? known_display_linear(display)
                                               : p.display_linear;
    if (lin.empty() && (m_gamut != Gamut::None || m_scale != 1)) {
        err = "hdrfilm does not know the primaries of display '" + display
              + "': name its linear space with --display-linear, or use --gamut none";
        return false;
    }
    if (cfg.find(src).empty() || (!lin.empty() && cfg.find(lin).empty())) {
        err = "unknown colour space '" + (cfg.find(src).empty() ? src : lin) + "'";
        return false;
    }
    const std::string enc_src = lin.empty() ? src : lin;
    try {
        auto dvt = OCIO::DisplayViewTransform::Create();
        dvt->setSrc(enc_src.c_str());
        dvt->setDisplay(display.c_str());
        dvt->setView(view.c_str());
        m_encode = config->getProcessor(dvt)->getOptimizedCPUProcessor(
            OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32, p.optimization);
    } catch (const OCIO::Exception& e) {
        err = std::string("cannot build the display transform: ") + e.what();
        return false;
    }
    if (!lin.empty()) {
        m_to_linear = cfg.processor(src, lin, err, p.optimization);
        if (!m_to_linear)
            return false;
    }
    return true;
}

namespace {

// NaN -> 0, +-Inf -> +-FLT_MAX: keeps finite input finite through matrices
// that could overflow near FLT_MAX.
inline float finite_or_clamped(float v)
{
    return std::isnan(v) ? 0.0f : std::min(std::max(v, -FLT_MAX), FLT_MAX);
}

}  // namespace

void DisplayPipeline::apply_rows(float* rows, int width, int nrows, int nch,
                                 int row_pixels) const
{
    if (!row_pixels)
        row_pixels = width;
    // Blocks of a few rows stay in cache across the three passes.
    const int block = std::max(1, 16384 / std::max(1, width));
    for (int y0 = 0; y0 < nrows; y0 += block) {
        const int n = std::min(block, nrows - y0);
        float* base = rows + size_t(y0) * row_pixels * nch;
        if (m_to_linear && !m_to_linear->isNoOp())
            apply_processor_rows(m_to_linear, base, width, n, nch, row_pixels);
        for (int j = 0; j < n; ++j) {
            float* p = base + size_t(j) * row_pixels * nch;
            for (int x = 0; x < width; ++x, p += nch) {
                float r = finite_or_clamped(p[0]), g = finite_or_clamped(p[1]),
                      b = finite_or_clamped(p[2]);
                if (m_gamut == Gamut::Scale) {
                    float m = std::max(r, std::max(g, b));
                    if (m > 1.0f) {
                        r /= m, g /= m, b /= m;
                    }
                    r = std::max(r, 0.0f), g = std::max(g, 0.0f), b = std::max(b, 0.0f);
                } else if (m_gamut == Gamut::Clip) {
                    r = std::clamp(r, 0.0f, 1.0f), g = std::clamp(g, 0.0f, 1.0f),
                    b = std::clamp(b, 0.0f, 1.0f);
                }
                if (m_inv_gamma > 0) {  // out = in^(1/gamma), negatives kept odd
                    r = std::copysign(std::pow(std::abs(r), m_inv_gamma), r);
                    g = std::copysign(std::pow(std::abs(g), m_inv_gamma), g);
                    b = std::copysign(std::pow(std::abs(b), m_inv_gamma), b);
                }
                p[0] = r * m_scale, p[1] = g * m_scale, p[2] = b * m_scale;
            }
        }
        if (m_encode && !m_encode->isNoOp())
            apply_processor_rows(m_encode, base, width, n, nch, row_pixels);
        for (int j = 0; j < n; ++j) {
            float* p = base + size_t(j) * row_pixels * nch;
            for (int x = 0; x < width * nch; x += nch)
                for (int c = 0; c < 3; ++c)
                    p[x + c] = finite_or_clamped(p[x + c]);
        }
    }
}

bool display_encode(ImageBuf& dst, const ImageBuf& src, const ColorConfig& cfg,
                    const std::string& src_cs, const DisplayParams& p, ROI roi, int nthreads)
{
    if (!prep(dst, src, roi, 3, "display_encode"))
        return false;
    DisplayPipeline pipe;
    std::string err;
    if (!pipe.build(cfg, src_cs, p, err)) {
        dst.errorfmt("display_encode: {}", err);
        return false;
    }
    ImageBufAlgo::parallel_image(roi, nthreads, [&](ROI r) {
        float* px = static_cast<float*>(dst.pixeladdr(r.xbegin, r.ybegin, r.zbegin));
        pipe.apply_rows(px, r.width(), r.height(), dst.nchannels(), dst.spec().width);
    });
    dst.specmod().attribute("oiio:ColorSpace", pipe.output_colorspace());
    return true;
}

}  // namespace hdrfilm
