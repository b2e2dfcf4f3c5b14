#include "hdrfilm/display.h"

#include "hdrfilm/algo.h"
#include "hdrfilm/channels.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace hdrfilm {

using namespace OIIO;

namespace {

// 3x3 inverse by the adjugate; false if singular.
bool invert3(const double a[9], double inv[9])
{
    const double c00 = a[4] * a[8] - a[5] * a[7], c01 = a[5] * a[6] - a[3] * a[8],
                 c02 = a[3] * a[7] - a[4] * a[6];
    const double det = a[0] * c00 + a[1] * c01 + a[2] * c02;
    if (!std::isfinite(det) || std::abs(det) < 1e-12)
        return false;
    const double r = 1.0 / det;
    inv[0] = c00 * r, inv[1] = (a[2] * a[7] - a[1] * a[8]) * r, inv[2] = (a[1] * a[5] - a[2] * a[4]) * r;
    inv[3] = c01 * r, inv[4] = (a[0] * a[8] - a[2] * a[6]) * r, inv[5] = (a[2] * a[3] - a[0] * a[5]) * r;
    inv[6] = c02 * r, inv[7] = (a[1] * a[6] - a[0] * a[7]) * r, inv[8] = (a[0] * a[4] - a[1] * a[3]) * r;
    return true;
}

void mul3(const double m[9], const double v[3], double out[3])
{
    for (int i = 0; i < 3; ++i)
        out[i] = m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2];
}

OCIO::MatrixTransformRcPtr matrix_transform(const double m3[9])
{
    const double m44[16] = {m3[0], m3[1], m3[2], 0, m3[3], m3[4], m3[5], 0,
                            m3[6], m3[7], m3[8], 0, 0,     0,     0,     1};
    auto t = OCIO::MatrixTransform::Create();
    t->setMatrix(m44);
    return t;
}

// Whether the view transform `name` is linear (a matrix): f(a + b) =
// f(a) + f(b) and f(k a) = k f(a) on a few colours, HDR ones included, as
// a tone curve is not.  Probed rather than read from the transform's type:
// a config may spell a matrix as a builtin, a group or a file.
bool linear_view_transform(const OCIO::ConstConfigRcPtr& config, const std::string& name)
{
    auto vt = config->getViewTransform(name.c_str());
    if (!vt)
        return true;
    OCIO::ConstTransformRcPtr t = vt->getTransform(OCIO::VIEWTRANSFORM_DIR_FROM_REFERENCE);
    OCIO::TransformDirection dir = OCIO::TRANSFORM_DIR_FORWARD;
    if (!t) {
        t = vt->getTransform(OCIO::VIEWTRANSFORM_DIR_TO_REFERENCE);
        dir = OCIO::TRANSFORM_DIR_INVERSE;
    }
    if (!t)
        return true;  // none: the identity
    OCIO::ConstCPUProcessorRcPtr cpu;
    try {
        cpu = config->getProcessor(t, dir)->getDefaultCPUProcessor();
    } catch (const OCIO::Exception&) {
        return false;  // then the display/view transform reports it
    }
    const float probes[][3] = {{0.18f, 0.18f, 0.18f}, {0.9f, 0.2f, 0.05f},
                               {0.05f, 0.6f, 0.3f}, {4.0f, 2.0f, 1.0f}};
    for (const auto& a : probes)
        for (const auto& b : probes) {
            float fa[3] = {a[0], a[1], a[2]}, fb[3] = {b[0], b[1], b[2]};
            float fab[3] = {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
            float f8a[3] = {8 * a[0], 8 * a[1], 8 * a[2]};
            cpu->applyRGB(fa), cpu->applyRGB(fb), cpu->applyRGB(fab), cpu->applyRGB(f8a);
            for (int c = 0; c < 3; ++c) {
                const double scale = 1e-4 * (std::abs(fa[c]) + std::abs(fb[c]) + 1e-3);
                if (std::abs(fab[c] - fa[c] - fb[c]) > scale
                    || std::abs(f8a[c] - 8 * fa[c]) > 8 * scale)
                    return false;
            }
        }
    return true;
}

}  // namespace

bool factor_display(const ColorConfig& cfg, const std::string& display_cs,
                    DisplayFactors& f, std::string& err)
{
    const std::string xyz = cfg.xyz(err);
    if (xyz.empty())
        return false;
    auto decode = cfg.processor(display_cs, xyz, err, OCIO::OPTIMIZATION_LOSSLESS);
    if (!decode)
        return false;
    auto dec = [&](double r, double g, double b, double out[3]) {
        float v[3] = {float(r), float(g), float(b)};
        decode->applyRGB(v);
        out[0] = v[0], out[1] = v[1], out[2] = v[2];
    };
    // Columns of M^-1: the decoded primaries at code 1, each scaled so
    // that they sum to the decoded white (as RGB -> XYZ matrices are made
    // from primaries and white, SMPTE RP 177), whose Y sets the scale.
    // The scaling allows a gain common to the three channels that depends
    // on the colour, such as the HLG OOTF's (BT.2100): the primaries keep
    // their directions under it.
    double d[9], white[3], dinv[9];
    for (int k = 0; k < 3; ++k) {
        double col[3];
        dec(k == 0, k == 1, k == 2, col);
        for (int i = 0; i < 3; ++i)
            d[3 * i + k] = col[i];
    }
    dec(1, 1, 1, white);
    if (!(white[1] > 0) || !std::isfinite(white[1]) || !invert3(d, dinv)) {
        err = "the code primaries and white of '" + display_cs + "' do not decode to a basis";
        return false;
    }
    double gain[3];
    mul3(dinv, white, gain);
    if (!(gain[0] > 0 && gain[1] > 0 && gain[2] > 0)) {
        err = "the white of '" + display_cs + "' is not inside its primaries";
        return false;
    }
    f.code_one = white[1];
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k)
            f.from_linear[3 * i + k] = d[3 * i + k] * gain[k] / f.code_one;
    if (!invert3(f.from_linear, f.to_linear)) {
        err = "the primaries of '" + display_cs + "' are not independent";
        return false;
    }
    auto rel = [&](double e, double v) {
        const double r = std::abs(e) / std::max(std::abs(v), 1e-3 * f.code_one);
        return std::isfinite(r) ? r : HUGE_VAL;
    };
    // The primaries are the axes of M and grey its diagonal, at every
    // code: one channel's code ramp decodes along its axis, grey along
    // (1,1,1).  f^-1 per channel is then channel k of M * decode(c e_k).
    constexpr int kSteps = 11;
    double curve[3][kSteps];
    f.error = 0;
    for (int s = 0; s < kSteps; ++s) {
        const double c = double(s) / (kSteps - 1);
        double x[3], lin[3];
        for (int k = 0; k < 3; ++k) {
            dec(k == 0 ? c : 0, k == 1 ? c : 0, k == 2 ? c : 0, x);
            mul3(f.to_linear, x, lin);
            curve[k][s] = lin[k];
            for (int j = 0; j < 3; ++j)
                if (j != k)
                    f.error = std::max(f.error, rel(lin[j], lin[k]));
        }
        dec(c, c, c, x);
        mul3(f.to_linear, x, lin);
        for (int j = 1; j < 3; ++j)
            f.error = std::max(f.error, rel(lin[j] - lin[0], lin[0]));
    }
    // Whether the channels are also independent of one another (no common
    // gain): decode(c) = M^-1 (f^-1(c_0), f^-1(c_1), f^-1(c_2)) on an 11^3
    // grid of codes.
    f.separable_error = 0;
    for (int r = 0; r < kSteps; ++r)
        for (int g = 0; g < kSteps; ++g)
            for (int b = 0; b < kSteps; ++b) {
                const int idx[3] = {r, g, b};
                double lin[3], want[3], got[3];
                for (int k = 0; k < 3; ++k)
                    lin[k] = curve[k][idx[k]];
                mul3(f.from_linear, lin, want);
                dec(r / double(kSteps - 1), g / double(kSteps - 1), b / double(kSteps - 1), got);
                for (int i = 0; i < 3; ++i)
                    f.separable_error = std::max(f.separable_error, rel(got[i] - want[i], got[i]));
            }
    if (!(f.error <= kFactorTolerance)) {
        err = Strutil::fmt::format("'{}' is not a 3x3 matrix of {} and a curve per channel "
                                   "(relative error {:.2g})",
                                   display_cs, xyz, f.error);
        return false;
    }
    return true;
}

bool find_display_view(const ColorConfig& cfg, const DisplayParams& p, std::string& display,
                       std::string& view, std::string& err)
{
    auto config = cfg.config();
    // The display and view, matched case-insensitively; "" = the defaults.
    const std::string want_display = p.display.empty() ? config->getDefaultDisplay() : p.display;
    display.clear();
    for (int i = 0; i < config->getNumDisplays(); ++i)
        if (Strutil::iequals(config->getDisplay(i), want_display))
            display = config->getDisplay(i);
    if (display.empty()) {
        std::vector<std::string> names;
        for (int i = 0; i < config->getNumDisplays(); ++i)
            names.emplace_back(config->getDisplay(i));
        err = "unknown display '" + want_display + "' (the config has: "
              + Strutil::join(names, ", ") + ")";
        return false;
    }
    const char* d = display.c_str();
    const std::string want_view = p.view.empty() ? config->getDefaultView(d) : p.view;
    view.clear();
    for (int i = 0; i < config->getNumViews(d); ++i)
        if (Strutil::iequals(config->getView(d, i), want_view))
            view = config->getView(d, i);
    if (view.empty()) {
        std::vector<std::string> names;
        for (int i = 0; i < config->getNumViews(d); ++i)
            names.emplace_back(config->getView(d, i));
        err = "display '" + display + "' has no view '" + want_view + "' (it has: "
              + Strutil::join(names, ", ") + ")";
        return false;
    }
    return true;
}

bool DisplayPipeline::build(const ColorConfig& cfg, const std::string& src,
                            const DisplayParams& p, std::string& err)
{
    OCIO::ConstTransformRcPtr encode;  // m_encode's transform
    m_table = CurveTable();
    m_built_config.reset();
    if (!build_processors(cfg, src, p, encode, err))
        return false;
    // The encoding as its matrix and curve table where it has that shape
    // (curve_table.h): OCIO's values to within CurveTable::kTolerance.
    // (CurveTable::build refuses a missing or no-op processor itself.)
    if (p.tabulate && encode)
        m_table.build(cfg.config(), encode, p.optimization, m_encode);
    m_built_config = cfg.config();
    m_built_src = src;
    m_built_params = p;
    return true;
}

bool DisplayPipeline::build_processors(const ColorConfig& cfg, const std::string& src,
                                       const DisplayParams& p, OCIO::ConstTransformRcPtr& encode_t,
                                       std::string& err)
{
    auto config = cfg.config();
    m_gamut = p.gamut;
    m_bound = 1;
    m_scale = 1;
    m_inv_gamma = 0;
    m_encode.reset();
    m_to_linear.reset();
    m_warning.clear();

    if (cfg.find(src).empty()) {
        err = "unknown colour space '" + src + "' (not in " + cfg.path() + ")";
        return false;
    }
    if (p.gamma > 0) {  // pbrt's plain power law on Rec.709 primaries
        // hdrfilm's name, which the ACES configs alias too.
        const std::string lin = cfg.find("lin_rec709");
        if (lin.empty()) {
            err = "--gamma needs a colour space lin_rec709 (linear Rec.709), which "
                  + cfg.path() + " lacks";
            return false;
        }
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

    if (!find_display_view(cfg, p, m_display, m_view, err))
        return false;
    const char* display = m_display.c_str();
    const char* view = m_view.c_str();
    m_out_cs = config->getDisplayViewColorSpaceName(display, view);
    if (m_out_cs == OCIO::OCIO_VIEW_USE_DISPLAY_NAME)
        m_out_cs = m_display;
    auto out_cs = config->getColorSpace(m_out_cs.c_str());
    if (!out_cs) {
        err = "view '" + m_view + "' of display '" + m_display + "' names no colour space";
        return false;
    }
    m_out_cs = out_cs->getName();
    const std::string vt = config->getDisplayViewTransformName(display, view);
    // A view transform that tone-maps (the ACES output transforms) sets the
    // display's luminance itself: the gamut rule's bound is then the
    // display's code 1, and --peak-nits does not apply.
    const bool tone_maps = !vt.empty() && !linear_view_transform(config, vt);
    const bool hdr = Strutil::iequals(out_cs->getEncoding(), "hdr-video");
    if (hdr && !tone_maps)
        m_scale = p.peak_nits / 100.0f;  // the builtins map 1.0 to 100 nits
    if (tone_maps && p.peak_nits != 100)
        m_warning = "--peak-nits is ignored: view '" + m_view
                    + "' sets the display's luminance itself";

    auto dvt = OCIO::DisplayViewTransform::Create();
    dvt->setDisplay(display);
    dvt->setView(view);
    auto cpu = [&](const OCIO::ConstTransformRcPtr& t) {
        return config->getProcessor(t)->getOptimizedCPUProcessor(
            OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32, p.optimization);
    };
    try {
        if (!p.display_linear.empty()) {
            // The user's linear space: gamut there, then the view from it.
            if (cfg.find(p.display_linear).empty()) {
                err = "unknown colour space '" + p.display_linear + "'";
                return false;
            }
            m_to_linear = cfg.processor(src, p.display_linear, err, p.optimization);
            if (!m_to_linear)
                return false;
            dvt->setSrc(p.display_linear.c_str());
            m_encode = cpu(dvt), encode_t = dvt;
            return true;
        }
        dvt->setSrc(src.c_str());
        // Raw (data) views pass the pixels unchanged, as OCIO does.
        if (out_cs->isData() || (m_gamut == Gamut::None && m_scale == 1)) {
            m_gamut = Gamut::None;
            m_encode = cpu(dvt), encode_t = dvt;
            return true;
        }
        DisplayFactors f;
        std::string why;
        if (!factor_display(cfg, m_out_cs, f, why)) {
            m_warning = "display '" + m_display + "': " + why
                        + ": no linear RGB for the gamut rule, using --gamut none"
                        + " (name one with --display-linear)";
            m_gamut = Gamut::None;
            m_scale = 1;
            m_encode = cpu(dvt), encode_t = dvt;
            return true;
        }
        const std::string xyz = cfg.xyz(err);
        // Display linear = the view's output decoded: OCIO cancels the
        // encoding against its inverse where it can.
        auto to_lin = OCIO::GroupTransform::Create();
        to_lin->appendTransform(dvt);
        auto decode = OCIO::ColorSpaceTransform::Create();
        decode->setSrc(m_out_cs.c_str());
        decode->setDst(xyz.c_str());
        to_lin->appendTransform(decode);
        to_lin->appendTransform(matrix_transform(f.to_linear));
        auto enc = OCIO::GroupTransform::Create();
        enc->appendTransform(matrix_transform(f.from_linear));
        auto encode = OCIO::ColorSpaceTransform::Create();
        encode->setSrc(xyz.c_str());
        encode->setDst(m_out_cs.c_str());
        enc->appendTransform(encode);
        m_to_linear = cpu(to_lin);
        m_encode = cpu(enc), encode_t = enc;
        if (tone_maps)
            m_bound = float(f.code_one);
    } catch (const OCIO::Exception& e) {
        err = std::string("cannot build the display transform: ") + e.what();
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
                // pbrt's rule with the display's 1.0 at m_bound.
                if (m_gamut == Gamut::Scale) {
                    float m = std::max(r, std::max(g, b));
                    if (m > m_bound) {
                        const float k = m_bound / m;
                        r *= k, g *= k, b *= k;
                    }
                    r = std::max(r, 0.0f), g = std::max(g, 0.0f), b = std::max(b, 0.0f);
                } else if (m_gamut == Gamut::Clip) {
                    r = std::clamp(r, 0.0f, m_bound), g = std::clamp(g, 0.0f, m_bound),
                    b = std::clamp(b, 0.0f, m_bound);
                }
                if (m_inv_gamma > 0) {  // out = in^(1/gamma), negatives kept odd
                    r = std::copysign(std::pow(std::abs(r), m_inv_gamma), r);
                    g = std::copysign(std::pow(std::abs(g), m_inv_gamma), g);
                    b = std::copysign(std::pow(std::abs(b), m_inv_gamma), b);
                }
                p[0] = r * m_scale, p[1] = g * m_scale, p[2] = b * m_scale;
            }
        }
        if (m_table.ok())
            m_table.apply_rows(base, width, n, nch, row_pixels);
        else if (m_encode && !m_encode->isNoOp())
            apply_processor_rows(m_encode, base, width, n, nch, row_pixels);
        for (int j = 0; j < n; ++j) {
            float* p = base + size_t(j) * row_pixels * nch;
            for (int x = 0; x < width * nch; x += nch)
                for (int c = 0; c < 3; ++c)
                    p[x + c] = finite_or_clamped(p[x + c]);
        }
    }
}

namespace {

// A luminance image (channels.h) as the grey of its luminance, R = G = B =
// Y (in an RGB space whose white has luminance 1, (Y, Y, Y) has luminance
// Y), through the same pipeline; with p.grey back to one channel.  A grey
// stays grey through a display whose white is the source's, so the three
// agree to rounding: G, whose weight in the luminance is largest, is kept.
bool encode_grey(ImageBuf& img, const ColorConfig& cfg, const std::string& src_cs,
                 const DisplayParams& p, ROI roi, int nthreads, std::string* warning,
                 DisplayPipeline* reuse)
{
    const ImageSpec& s = img.spec();
    const std::string yname = s.channel_name(0);
    const size_t dot = yname.rfind('.');
    const std::string prefix = dot == std::string::npos ? "" : yname.substr(0, dot + 1);
    std::vector<int> order = {0, 0, 0};
    std::vector<std::string> names = {prefix + "R", prefix + "G", prefix + "B"};
    for (int c = 1; c < s.nchannels; ++c)
        order.push_back(c), names.push_back(s.channel_name(c));
    const int alpha = s.alpha_channel;
    ImageBuf rgb;
    if (!ImageBufAlgo::channels(rgb, img, int(order.size()), order, {}, names, false, nthreads)) {
        img.errorfmt("display_encode: {}", rgb.geterror());
        return false;
    }
    rgb.specmod().alpha_channel = alpha >= 1 ? alpha + 2 : -1;
    roi.chend = rgb.nchannels();
    if (!display_encode(rgb, rgb, cfg, src_cs, p, roi, nthreads, warning, reuse)) {
        img.errorfmt("{}", rgb.geterror());
        return false;
    }
    if (!p.grey) {
        img = std::move(rgb);
        return true;
    }
    order.assign(1, 1);
    names.assign(1, yname);
    for (int c = 3; c < rgb.nchannels(); ++c)
        order.push_back(c), names.push_back(rgb.spec().channel_name(c));
    ImageBuf grey;
    ImageBufAlgo::channels(grey, rgb, int(order.size()), order, {}, names, false, nthreads);
    grey.specmod().alpha_channel = alpha;
    img = std::move(grey);
    return true;
}

}  // namespace

bool display_encode(ImageBuf& dst, const ImageBuf& src, const ColorConfig& cfg,
                    const std::string& src_cs, const DisplayParams& p, ROI roi, int nthreads,
                    std::string* warning, DisplayPipeline* reuse)
{
    if (!prep(dst, src, roi, 1, "display_encode"))
        return false;
    if (colour_channels(dst.spec()) == 1)
        return encode_grey(dst, cfg, src_cs, p, roi, nthreads, warning, reuse);
    DisplayPipeline local;
    DisplayPipeline& pipe = reuse ? *reuse : local;
    std::string err;
    if (!pipe.built_for(cfg, src_cs, p) && !pipe.build(cfg, src_cs, p, err)) {
        dst.errorfmt("display_encode: {}", err);
        return false;
    }
    if (warning) {
        *warning = pipe.warning();
        if (p.grey)  // asked of a colour image: said, not silently ignored
            *warning += std::string(warning->empty() ? "" : "; ")
                        + "--grey is for luminance images (one Y channel): this one has colour "
                          "channels, written as colour";
    }
    ImageBufAlgo::parallel_image(roi, nthreads, [&](ROI r) {
        float* px = static_cast<float*>(dst.pixeladdr(r.xbegin, r.ybegin, r.zbegin));
        pipe.apply_rows(px, r.width(), r.height(), dst.nchannels(), dst.spec().width);
    });
    dst.specmod().attribute("oiio:ColorSpace", pipe.output_colorspace());
    return true;
}

}  // namespace hdrfilm
