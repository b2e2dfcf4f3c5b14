// hdrbloom's public functions (bloom.h): the source S from the input, the
// glow by the method asked for (direct.cpp, fft.cpp, fast.cpp, auto.cpp),
// and the blend into the region of interest.
#include "bloom_pvt.h"

#include "hdrfilm/algo.h"

namespace hdrfilm {

using namespace OIIO;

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

// roi's pixels of `dst` (src's pixels, or src itself): the blend
// out = (1 - w) in + w bloom, or with a threshold out = in + w bloom, or
// the glow alone.  Channels past the third are left as they are.
void write_result(ImageBuf& dst, const ROI& roi, const Source& s, const std::vector<float> g[3],
                  const BloomParams& p, bool blend, int nthreads)
{
    const ROI all = dst.roi();  // S's pixel (0, 0) is dst's (xbegin, ybegin)
    const int nch = dst.nchannels();
    const double w = p.weight;
    parallel_rows(roi.ybegin, roi.yend, nthreads, [&](int64_t y) {
        float* o = static_cast<float*>(dst.pixeladdr(roi.xbegin, int(y)));
        for (int x = roi.xbegin; x < roi.xend; ++x, o += nch) {
            const size_t i = size_t(y - all.ybegin) * s.w + (x - all.xbegin);
            for (int c = 0; c < 3; ++c) {
                if (!blend) {
                    o[c] = g[c][i];
                } else {
                    double v = p.threshold >= 0 ? o[c] + w * g[c][i]
                                                : (1 - w) * o[c] + w * g[c][i];
                    o[c] = std::isfinite(v) ? float(std::clamp(v, -3.0e38, 3.0e38)) : 0.0f;
                }
            }
        }
    });
}

// bloom() and bloom_glow(): the glow from all of src, into roi of dst.
bool run(ImageBuf& dst, const ImageBuf& src, const BloomParams& p, BloomMethod method, int factor,
         bool blend, BloomReport* report, ROI roi, int nthreads, const char* name)
{
    if (!prep(dst, src, roi, 3, name))
        return false;
    const Source s = make_source(src, p, nthreads);  // before dst is written: it may be src
    BloomReport rep;
    std::vector<float> g[3];
    compute_glow(s, p, method, factor, nthreads, g, rep);
    write_result(dst, roi, s, g, p, blend, nthreads);
    if (report)
        *report = rep;
    return true;
}

}  // namespace
}  // namespace bloom_pvt

bool bloom(ImageBuf& dst, const ImageBuf& src, const BloomParams& p, BloomReport* report,
           ROI roi, int nthreads)
{
    return bloom_pvt::run(dst, src, p, p.method, 0, true, report, roi, nthreads, "bloom");
}

bool bloom_glow(ImageBuf& glow, const ImageBuf& src, const BloomParams& p, BloomMethod method,
                int fast_factor, BloomReport* report, ROI roi, int nthreads)
{
    return bloom_pvt::run(glow, src, p, method, fast_factor, false, report, roi, nthreads,
                          "bloom_glow");
}

}  // namespace hdrfilm
