// hdrbloom's public functions (bloom.h): the source S from the input, the
// glow by the method asked for (direct.cpp, fft.cpp, fast.cpp, auto.cpp),
// and the blend into the region of interest.
#include "bloom_pvt.h"

#include "hdrfilm/algo.h"
#include "hdrfilm/channels.h"
#include "hdrfilm/memory.h"

#include <OpenImageIO/strutil.h>

#include <mutex>

namespace hdrfilm {

using namespace OIIO;

double bloom_radius_px(const BloomParams& p, int w, int h)
{
    return p.radius_px >= 0 ? p.radius_px : p.radius * std::max(w, h) / 2.0;
}

namespace bloom_pvt {

namespace {
std::mutex g_kept_mutex;
std::vector<std::vector<float>> g_kept;  // planes kept for the next frame
constexpr size_t kKept = 6;              // S and the glow
}  // namespace

std::vector<float> take_plane(size_t n)
{
    std::vector<float> v;
    {
        std::lock_guard<std::mutex> lock(g_kept_mutex);
        auto best = g_kept.end();  // the smallest that holds n
        for (auto it = g_kept.begin(); it != g_kept.end(); ++it)
            if (it->capacity() >= n && (best == g_kept.end() || it->capacity() < best->capacity()))
                best = it;
        if (best != g_kept.end()) {
            v = std::move(*best);
            g_kept.erase(best);
        }
    }
    v.resize(n);
    return v;
}

void keep_plane(std::vector<float>&& v)
{
    if (v.capacity() == 0)
        return;
    std::lock_guard<std::mutex> lock(g_kept_mutex);
    g_kept.push_back(std::move(v));
    if (g_kept.size() > kKept)  // the smallest goes
        g_kept.erase(std::min_element(g_kept.begin(), g_kept.end(), [](const auto& a, const auto& b) {
            return a.capacity() < b.capacity();
        }));
    v = {};
}

namespace {

// S: the input's colour, or with a threshold T each pixel's excess above T
// in relative luminance, S = in max(0, Y - T) / Y (pbrt-v4's bloom level).
Source make_source(const ImageBuf& src, const BloomParams& p, int nthreads)
{
    Source s;
    const ROI roi = src.roi();
    s.w = roi.width(), s.h = roi.height();
    for (auto& v : s.c)
        v = take_plane(size_t(s.w) * s.h);
    const int nch = src.nchannels();
    // A luminance image (channels.h): its Y in the three planes, glowing as
    // a grey would (one plane is written back).
    const bool grey = colour_channels(src.spec()) == 1;
    parallel_rows(0, s.h, nthreads, [&](int64_t y) {
        const float* px = static_cast<const float*>(src.pixeladdr(roi.xbegin, roi.ybegin + int(y)));
        for (int x = 0; x < s.w; ++x, px += nch) {
            double k = 1;
            if (p.threshold >= 0) {  // the excess above T feeds the glow
                double Y = grey ? px[0] : luminance(p.luma, px[0], px[1], px[2]);
                k = Y > p.threshold ? (Y - p.threshold) / Y : 0.0;
            }
            for (int c = 0; c < 3; ++c)
                s.c[c][size_t(y) * s.w + x] = float(px[grey ? 0 : c] * k);
        }
    });
    return s;
}

// Whether any weight falls on a pixel: then on every pixel (d > 1 puts
// weight on the 4-neighbours, one of which is in any image of 2 pixels or
// more; the centre has weight 1), else on none.
bool glows(const BloomParams& p, double d, int w, int h)
{
    return (p.include_center && d > 0) || (d > 1 && (w > 1 || h > 1));
}

// The bytes a method allocates for the glow of a w x h image, S included
// (12 bytes a pixel), its frames not: what --max-memory weighs.  fast and
// direct: S and the glow; fast also its cells and the bright pixels' mask
// and magnitudes; fft: S, whose planes become the glow, and fft_memory.
double glow_memory(BloomMethod method, const BloomParams& p, int w, int h)
{
    const double P = double(w) * h, d = bloom_radius_px(p, w, h);
    const double S = 12 * P;
    switch (method) {
    case BloomMethod::Direct: return 2 * S;
    case BloomMethod::FFT: {
        const int R = int(std::ceil(d));
        return S + 5 * P + fft_memory(w, h, std::min(R, w - 1), std::min(R, h - 1));
    }
    case BloomMethod::Fast:
    case BloomMethod::Auto: {
        const int k = std::max(2, fast_factor_for(d, p));
        const int nx = (w + k - 1) / k + 4, ny = (h + k - 1) / k + 4;  // fast.cpp's Cells
        const double Rc = std::ceil(d / k);
        return 2 * S + 5 * P + 24 * double(h) * nx + 48 * double(nx) * ny
               + fft_memory(nx, ny, int(std::min(Rc, nx - 1.0)), int(std::min(Rc, ny - 1.0)));
    }
    }
    return 2 * S;
}

// The glow of every pixel of S, by `method` (fast at `factor`, 0 = its
// own).  False, with `err`, where auto would need fft and fft exceeds
// --max-memory.
bool compute_glow(Source& s, const BloomParams& p, BloomMethod method, int factor, int nthreads,
                  std::vector<float> g[3], BloomReport& rep, std::string& err)
{
    const double d = bloom_radius_px(p, s.w, s.h);
    rep.used = method;
    if (method == BloomMethod::Fast)
        rep.factor = factor > 0 ? factor : fast_factor_for(d, p);
    if (!glows(p, d, s.w, s.h)) {  // no weight anywhere: the blend gives the input back
        for (int c = 0; c < 3; ++c) {
            if (p.threshold >= 0) {
                g[c] = take_plane(s.c[c].size());
                std::fill(g[c].begin(), g[c].end(), 0.0f);
            } else {
                g[c] = std::move(s.c[c]);
            }
        }
        return true;
    }
    if (method == BloomMethod::Fast && rep.factor <= 1)
        method = BloomMethod::FFT;
    if (method != BloomMethod::FFT)
        for (int c = 0; c < 3; ++c) {
            g[c] = take_plane(s.c[c].size());
            std::fill(g[c].begin(), g[c].end(), 0.0f);
        }
    switch (method) {
    case BloomMethod::Direct: glow_direct(s, p, d, g, nthreads); break;
    case BloomMethod::FFT: glow_fft(s, p, d, g, nthreads, rep); break;
    case BloomMethod::Fast: glow_fast(s, p, d, rep.factor, g, nthreads, rep); break;
    case BloomMethod::Auto: {
        const double fft = glow_memory(BloomMethod::FFT, p, s.w, s.h);
        std::string why;
        const bool fft_fits = memory_allows(fft, "fft", why);
        glow_auto(s, p, d, g, nthreads, rep, fft_fits);
        if (rep.used == BloomMethod::FFT && !fft_fits) {
            err = OIIO::Strutil::fmt::format(
                "fast's checked error {:.3g} is over --tolerance {:.3g}, and fft {}",
                rep.checked_error, p.tolerance, why);
            return false;
        }
        break;
    }
    }
    return true;
}

// roi's pixels of `dst` (src's pixels, or src itself): the blend
// out = (1 - w) in + w bloom, or with a threshold out = in + w bloom, or
// the glow alone.  Channels past the colour (three, or a luminance image's
// one) are left as they are.
void write_result(ImageBuf& dst, const ROI& roi, const Source& s, const std::vector<float> g[3],
                  const BloomParams& p, bool blend, int nthreads)
{
    const ROI all = dst.roi();  // S's pixel (0, 0) is dst's (xbegin, ybegin)
    const int nch = dst.nchannels(), ncolour = colour_channels(dst.spec());
    const double w = p.weight;
    const bool added = p.threshold >= 0;
    // In float where the sum stays finite (the output is float: one
    // rounding more than in double, half an ulp); in double, clamped, where
    // it would overflow float.
    const float wf = float(w), keep = added ? 1.0f : float(1 - w);
    parallel_rows(roi.ybegin, roi.yend, nthreads, [&](int64_t y) {
        float* o = static_cast<float*>(dst.pixeladdr(roi.xbegin, int(y)));
        const size_t i0 = size_t(y - all.ybegin) * s.w + (roi.xbegin - all.xbegin);
        for (int c = 0; c < ncolour; ++c) {
            const float* gc = &g[c][i0];
            float* oc = o + c;
            const int n = roi.xend - roi.xbegin;
            if (!blend) {
                for (int x = 0; x < n; ++x)
                    oc[size_t(x) * nch] = gc[x];
                continue;
            }
            for (int x = 0; x < n; ++x) {
                float& out = oc[size_t(x) * nch];
                const float v = keep * out + wf * gc[x];
                if (std::isfinite(v)) {
                    out = v;
                } else {
                    const double dv = added ? out + w * gc[x] : (1 - w) * out + w * gc[x];
                    out = std::isfinite(dv) ? float(std::clamp(dv, -3.0e38, 3.0e38)) : 0.0f;
                }
            }
        }
    });
}

// bloom() and bloom_glow(): the glow from all of src, into roi of dst.
bool run(ImageBuf& dst, const ImageBuf& src, const BloomParams& p, BloomMethod method, int factor,
         bool blend, BloomReport* report, ROI roi, int nthreads, const char* name)
{
    if (!src.initialized() || src.spec().format != OIIO::TypeFloat)
        return prep(dst, src, roi, 1, name);  // its error
    // --max-memory (memory.h), before anything is allocated: the frames
    // (dst a copy unless it is src) and the method's own (auto: fast's; fft's
    // is weighed if the check sends it there).
    const OIIO::ImageSpec& spec = src.spec();
    const double frames = double(spec.image_bytes()) * (&dst == &src ? 1 : 2);
    const double need = frames + glow_memory(method, p, spec.width, spec.height);
    std::string err;
    if (!memory_allows(need, OIIO::Strutil::fmt::format("a {}x{} frame by {}", spec.width,
                                                        spec.height, name_of(kBloomMethods, method)),
                       err)) {
        dst.errorfmt("{}: {}", name, err);
        return false;
    }
    if (!prep(dst, src, roi, 1, name))
        return false;
    Source s = make_source(src, p, nthreads);  // before dst is written: it may be src
    BloomReport rep;
    std::vector<float> g[3];
    if (!compute_glow(s, p, method, factor, nthreads, g, rep, err)) {
        dst.errorfmt("{}: {}", name, err);
        return false;
    }
    // Without weight anywhere the blend would give the input back but for
    // float rounding ((1 - w) in + w in): dst, which prep() made a copy of
    // the input, is left exactly so.
    if (!blend || glows(p, bloom_radius_px(p, s.w, s.h), s.w, s.h))
        write_result(dst, roi, s, g, p, blend, nthreads);
    for (int c = 0; c < 3; ++c)
        keep_plane(std::move(s.c[c])), keep_plane(std::move(g[c]));
    if (report)
        *report = rep;
    return true;
}

}  // namespace
}  // namespace bloom_pvt

void bloom_release()
{
    std::lock_guard<std::mutex> lock(bloom_pvt::g_kept_mutex);
    bloom_pvt::g_kept.clear();
    bloom_pvt::g_kept.shrink_to_fit();
}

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
