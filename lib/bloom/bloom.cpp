// hdrbloom's public functions (bloom.h): the source S from the input, the
// glow by the method asked for (direct.cpp, fft.cpp, fast.cpp, auto.cpp),
// and the blend.
#include "bloom_pvt.h"

namespace hdrfilm {

using namespace OIIO;

bool parse_bloom_method(const std::string& s, BloomMethod& m)
{
    if (s == "direct")
        m = BloomMethod::Direct;
    else if (s == "fft")
        m = BloomMethod::FFT;
    else if (s == "fast")
        m = BloomMethod::Fast;
    else if (s == "auto")
        m = BloomMethod::Auto;
    else
        return false;
    return true;
}

const char* bloom_method_name(BloomMethod m)
{
    switch (m) {
    case BloomMethod::Direct: return "direct";
    case BloomMethod::FFT: return "fft";
    case BloomMethod::Fast: return "fast";
    case BloomMethod::Auto: return "auto";
    }
    return "?";
}

double bloom_radius_px(const BloomParams& p, int w, int h)
{
    return p.radius_px > 0 ? p.radius_px : p.radius * std::max(w, h) / 2.0;
}

namespace bloom_pvt {
namespace {

// S: the input's colour, or with a threshold T each pixel's excess above T
// in relative luminance, S = in max(0, Y - T) / Y (pbrt-v4's bloom level).
Source make_source(const ImageBuf& src, const BloomParams& p, int nthreads)
{
    Source s;
    const ROI roi = src.roi();
    s.w = roi.width(), s.h = roi.height();
    for (auto& v : s.c)
        v.resize(size_t(s.w) * s.h);
    const int nch = src.nchannels();
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        const float* px = static_cast<const float*>(src.pixeladdr(roi.xbegin, roi.ybegin + int(y)));
        for (int x = 0; x < s.w; ++x, px += nch) {
            double k = 1;
            if (p.threshold >= 0) {  // the excess above T feeds the glow
                double Y = luminance(p.luma, px[0], px[1], px[2]);
                k = Y > p.threshold ? (Y - p.threshold) / Y : 0.0;
            }
            for (int c = 0; c < 3; ++c)
                s.c[c][size_t(y) * s.w + x] = float(px[c] * k);
        }
    });
    return s;
}

// The glow of every pixel of S, by `method` (fast at `factor`, 0 = its own).
void compute_glow(const Source& s, const BloomParams& p, BloomMethod method, int factor,
                  int nthreads, std::vector<float> g[3], BloomReport& rep)
{
    const double d = bloom_radius_px(p, s.w, s.h);
    for (int c = 0; c < 3; ++c)
        g[c].assign(s.c[c].size(), 0.0f);
    rep.used = method;
    switch (method) {
    case BloomMethod::Direct: glow_direct(s, p, d, g, nthreads); break;
    case BloomMethod::FFT: glow_fft(s, p, d, g, nthreads, rep); break;
    case BloomMethod::Fast:
        rep.factor = factor > 0 ? factor : fast_factor_for(d);
        if (rep.factor > 1)
            glow_fast(s, p, d, rep.factor, g, nthreads, rep);
        else
            glow_fft(s, p, d, g, nthreads, rep);
        break;
    case BloomMethod::Auto: glow_auto(s, p, d, g, nthreads, rep); break;
    }
}

// `dst` = the blend out = (1 - w) in + w bloom, or with a threshold
// out = in + w bloom, or the glow alone; channels past the third copied.
void write_result(ImageBuf& dst, const ImageBuf& src, const Source& s, const std::vector<float> g[3],
                  const BloomParams& p, bool blend, int nthreads)
{
    ImageSpec spec = src.spec();
    spec.set_format(TypeFloat);
    ImageBuf out(spec);
    const ROI roi = src.roi();
    const int nch = src.nchannels();
    const double w = p.weight;
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        const float* in = static_cast<const float*>(src.pixeladdr(roi.xbegin, roi.ybegin + int(y)));
        float* o = static_cast<float*>(out.pixeladdr(roi.xbegin, roi.ybegin + int(y)));
        for (int x = 0; x < s.w; ++x, in += nch, o += nch) {
            const size_t i = size_t(y) * s.w + x;
            for (int c = 0; c < nch; ++c) {
                if (c >= 3) {
                    o[c] = in[c];  // alpha and others, as they were
                } else if (!blend) {
                    o[c] = g[c][i];
                } else {
                    double v = p.threshold >= 0 ? in[c] + w * g[c][i]
                                                : (1 - w) * in[c] + w * g[c][i];
                    o[c] = std::isfinite(v) ? float(std::clamp(v, -3.0e38, 3.0e38)) : 0.0f;
                }
            }
        }
    });
    dst = std::move(out);
}

}  // namespace
}  // namespace bloom_pvt

using namespace bloom_pvt;

bool bloom_glow(ImageBuf& glow, const ImageBuf& src, const BloomParams& p, BloomMethod method,
                int nthreads, BloomReport* report, int fast_factor)
{
    if (src.nchannels() < 3 || src.spec().format != TypeFloat) {
        glow.errorfmt("bloom needs a float image with 3 colour channels");
        return false;
    }
    Source s = make_source(src, p, nthreads);
    std::vector<float> g[3];
    BloomReport rep;
    compute_glow(s, p, method, fast_factor, nthreads, g, rep);
    if (report)
        *report = rep;
    write_result(glow, src, s, g, p, false, nthreads);
    return true;
}

bool bloom(ImageBuf& dst, const ImageBuf& src, const BloomParams& p, int nthreads,
           BloomReport* report)
{
    if (src.nchannels() < 3 || src.spec().format != TypeFloat) {
        dst.errorfmt("bloom needs a float image with 3 colour channels");
        return false;
    }
    Source s = make_source(src, p, nthreads);
    std::vector<float> g[3];
    BloomReport rep;
    compute_glow(s, p, p.method, 0, nthreads, g, rep);
    if (report)
        *report = rep;
    write_result(dst, src, s, g, p, true, nthreads);
    return true;
}

}  // namespace hdrfilm
