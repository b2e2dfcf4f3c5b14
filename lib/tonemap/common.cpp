// The common model of tone reproduction: luminance, shot statistics, the
// operator table, and applying a scale.  See tonemap.h and docs/tonemap.md.
#include "hdrfilm/algo.h"
#include "hdrfilm/imageio.h"
#include "hdrfilm/parallel.h"
#include "operators.h"

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/strutil.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>

namespace hdrfilm {

using namespace OIIO;

Luminance luminance(const ImageBuf& img, const float w[3], int nthreads)
{
    Luminance L;
    const ROI roi = img.roi();
    L.width = roi.width();
    L.height = roi.height();
    L.Yr.resize(size_t(L.width) * L.height);
    const int nch = img.nchannels();
    ImageBufAlgo::parallel_image(roi, paropt(nthreads), [&](ROI r) {
        for (int y = r.ybegin; y < r.yend; ++y) {
            const float* p = static_cast<const float*>(img.pixeladdr(r.xbegin, y));
            float* out = &L.Yr[size_t(y - roi.ybegin) * L.width + (r.xbegin - roi.xbegin)];
            for (int x = r.xbegin; x < r.xend; ++x, p += nch) {
                // In double: rgb near FLT_MAX must not overflow to Inf.
                double Y = double(w[0]) * p[0] + double(w[1]) * p[1] + double(w[2]) * p[2];
                *out++ = Y > 0 ? float(std::min(Y, 3.0e38)) : 0.0f;  // NaN, negatives -> 0
            }
        }
    });
    return L;
}

double ToneStats::log_average() const
{
    return count > 0 ? std::exp(log_sum / double(count)) : kDelta;
}

double ToneStats::percentile(double p) const
{
    if (count <= 0 || hist.empty())
        return 0;
    if (p >= 100)
        return ymax;
    double want = std::clamp(p, 0.0, 100.0) / 100.0 * double(count);
    double acc = double(zeros);
    if (acc >= want)
        return 0;
    const double step = (kLogHi - kLogLo) / kBins;
    for (int i = 0; i < kBins; ++i) {
        if (acc + hist[i] >= want) {
            double t = hist[i] > 0 ? (want - acc) / hist[i] : 0;
            return std::min(ymax, std::pow(10.0, kLogLo + (i + t) * step));
        }
        acc += hist[i];
    }
    return ymax;
}

void ToneStats::merge(const ToneStats& o)
{
    if (o.count == 0)
        return;
    if (count == 0) {
        *this = o;
        return;
    }
    log_sum += o.log_sum;
    ymin = ymin > 0 && o.ymin > 0 ? std::min(ymin, o.ymin) : std::max(ymin, o.ymin);
    ymax = std::max(ymax, o.ymax);
    count += o.count;
    zeros += o.zeros;
    auto add = [](std::vector<double>& a, const std::vector<double>& b) {
        if (a.empty())
            a = b;
        else if (!b.empty())
            for (size_t i = 0; i < a.size() && i < b.size(); ++i)
                a[i] += b[i];
    };
    add(hist, o.hist);
    if (!o.fovea_hist.empty()) {
        fovea_min = fovea_count ? std::min(fovea_min, o.fovea_min) : o.fovea_min;
        fovea_max = std::max(fovea_max, o.fovea_max);
        fovea_count += o.fovea_count;
    }
    add(fovea_hist, o.fovea_hist);
}

namespace {

void hist_add(std::vector<double>& h, int64_t& zeros, double Y)
{
    const double step = (ToneStats::kLogHi - ToneStats::kLogLo) / ToneStats::kBins;
    if (!(Y > 0)) {
        ++zeros;
        return;
    }
    // fast_log10: 3.8e-6 max error (fmath.h), far inside one 0.005-decade bin.
    double b = (double(fast_log10(float(std::min(Y, 3.0e38)))) - ToneStats::kLogLo) / step;
    if (b < 0) {
        ++zeros;
        return;
    }
    h[std::min(int(b), ToneStats::kBins - 1)] += 1;
}

}  // namespace

ToneStats compute_stats(const Luminance& L, double K, int nthreads)
{
    ToneStats s;
    s.hist.assign(ToneStats::kBins, 0.0);
    std::mutex m;
    double ymin = std::numeric_limits<double>::infinity();
    parallel_for_chunked(0, int64_t(L.Yr.size()), 1 << 16, [&](int64_t b, int64_t e) {
        ToneStats part;
        part.hist.assign(ToneStats::kBins, 0.0);
        double lmin = std::numeric_limits<double>::infinity(), lmax = 0, lsum = 0;
        for (int64_t i = b; i < e; ++i) {
            double Y = K * L.Yr[i];
            // fast_log: 7.6e-6 max absolute error (fmath.h), so the
            // log-average is within 7.6e-6 relative of the exact one.
            lsum += fast_log(float(std::min(ToneStats::kDelta + Y, 3.0e38)));
            if (Y > 0)
                lmin = std::min(lmin, Y);
            lmax = std::max(lmax, Y);
            hist_add(part.hist, part.zeros, Y);
        }
        std::lock_guard<std::mutex> lock(m);
        s.log_sum += lsum;
        ymin = std::min(ymin, lmin);
        s.ymax = std::max(s.ymax, lmax);
        s.zeros += part.zeros;
        for (int i = 0; i < ToneStats::kBins; ++i)
            s.hist[i] += part.hist[i];
    }, coarse(nthreads));
    s.count = int64_t(L.Yr.size());
    s.ymin = std::isfinite(ymin) ? ymin : 0;
    return s;
}

void add_fovea_stats(ToneStats& s, const Luminance& L, double K, double fov)
{
    // One pixel per degree: fov pixels across, box-filtered.
    const int fw = std::max(1, std::min(L.width, int(std::lround(fov))));
    const int fh = std::max(1, std::min(L.height, int(std::lround(fov * L.height / L.width))));
    s.fovea_hist.assign(ToneStats::kBins, 0.0);
    int64_t zeros = 0;
    double fmin = std::numeric_limits<double>::infinity(), fmax = 0;
    for (int j = 0; j < fh; ++j) {
        const int y0 = int(int64_t(j) * L.height / fh), y1 = int(int64_t(j + 1) * L.height / fh);
        for (int i = 0; i < fw; ++i) {
            const int x0 = int(int64_t(i) * L.width / fw), x1 = int(int64_t(i + 1) * L.width / fw);
            double sum = 0;
            for (int y = y0; y < y1; ++y)
                for (int x = x0; x < x1; ++x)
                    sum += L.at(x, y);
            double Y = K * sum / (double(x1 - x0) * (y1 - y0));
            if (Y > 0)
                fmin = std::min(fmin, Y);
            fmax = std::max(fmax, Y);
            hist_add(s.fovea_hist, zeros, Y);
        }
    }
    s.fovea_count = int64_t(fw) * fh;
    s.fovea_min = std::isfinite(fmin) ? fmin : 0;
    s.fovea_max = fmax;
}

// ---- JSON: our own small format, written and read here -----------------

namespace {

std::string json_array(const std::vector<double>& v)
{
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i)
        s += (i ? "," : "") + Strutil::fmt::format("{:.17g}", v[i]);
    return s + "]";
}

}  // namespace

std::string ToneStats::to_json() const
{
    std::string s = "{\n";
    s += Strutil::fmt::format("  \"format\": \"hdrfilm-tonestats 1\",\n");
    s += Strutil::fmt::format("  \"count\": {},\n  \"log_sum\": {:.17g},\n", count, log_sum);
    s += Strutil::fmt::format("  \"log_average\": {:.17g},\n", log_average());
    s += Strutil::fmt::format("  \"min\": {:.17g},\n  \"max\": {:.17g},\n", ymin, ymax);
    s += Strutil::fmt::format("  \"p50\": {:.9g}, \"p90\": {:.9g}, \"p99\": {:.9g}, \"p99.9\": {:.9g},\n",
                              percentile(50), percentile(90), percentile(99), percentile(99.9));
    s += Strutil::fmt::format("  \"zeros\": {},\n", zeros);
    s += Strutil::fmt::format("  \"hist_log10\": [{}, {}, {}],\n", kLogLo, kLogHi, kBins);
    s += "  \"hist\": " + json_array(hist);
    if (!fovea_hist.empty()) {
        s += Strutil::fmt::format(",\n  \"fovea_count\": {},\n  \"fovea_min\": {:.17g},\n"
                                  "  \"fovea_max\": {:.17g},\n",
                                  fovea_count, fovea_min, fovea_max);
        s += "  \"fovea_hist\": " + json_array(fovea_hist);
    }
    return s + "\n}\n";
}

bool ToneStats::from_json(const std::string& text, std::string& err)
{
    *this = ToneStats();
    // A flat object of numbers and number arrays: scan "key": value pairs.
    size_t pos = 0;
    auto skip = [&] {
        while (pos < text.size() && std::isspace((unsigned char)text[pos]))
            ++pos;
    };
    auto number = [&](double& v) {
        skip();
        const char* start = text.c_str() + pos;
        char* end = nullptr;
        v = std::strtod(start, &end);
        if (end == start)
            return false;
        pos += size_t(end - start);
        return true;
    };
    bool have_count = false, have_sum = false;
    skip();
    if (pos >= text.size() || text[pos] != '{') {
        err = "not a statistics file (expected a JSON object)";
        return false;
    }
    ++pos;
    for (;;) {
        skip();
        if (pos < text.size() && text[pos] == '}')
            break;
        if (pos >= text.size() || text[pos] != '"') {
            err = "malformed statistics file";
            return false;
        }
        size_t close = text.find('"', pos + 1);
        if (close == std::string::npos) {
            err = "malformed statistics file";
            return false;
        }
        std::string key = text.substr(pos + 1, close - pos - 1);
        pos = close + 1;
        skip();
        if (pos >= text.size() || text[pos] != ':') {
            err = "malformed statistics file";
            return false;
        }
        ++pos;
        skip();
        if (pos < text.size() && text[pos] == '"') {  // a string value
            size_t e = text.find('"', pos + 1);
            if (e == std::string::npos) {
                err = "malformed statistics file";
                return false;
            }
            if (key == "format" && text.substr(pos + 1, e - pos - 1) != "hdrfilm-tonestats 1") {
                err = "not an hdrfilm statistics file";
                return false;
            }
            pos = e + 1;
        } else if (pos < text.size() && text[pos] == '[') {
            ++pos;
            std::vector<double> arr;
            for (;;) {
                skip();
                if (pos < text.size() && text[pos] == ']') {
                    ++pos;
                    break;
                }
                double v;
                if (!number(v)) {
                    err = "malformed number in '" + key + "'";
                    return false;
                }
                arr.push_back(v);
                skip();
                if (pos < text.size() && text[pos] == ',')
                    ++pos;
            }
            if (key == "hist")
                hist = arr;
            else if (key == "fovea_hist")
                fovea_hist = arr;
            else if (key == "hist_log10"
                     && (arr.size() != 3 || arr[0] != kLogLo || arr[1] != kLogHi || arr[2] != kBins)) {
                err = "histogram layout differs from this version's";
                return false;
            }
        } else {
            double v;
            if (!number(v) || !std::isfinite(v)) {
                err = "malformed number in '" + key + "'";
                return false;
            }
            if (key == "count")
                count = int64_t(v), have_count = true;
            else if (key == "log_sum")
                log_sum = v, have_sum = true;
            else if (key == "min")
                ymin = v;
            else if (key == "max")
                ymax = v;
            else if (key == "zeros")
                zeros = int64_t(v);
            else if (key == "fovea_count")
                fovea_count = int64_t(v);
            else if (key == "fovea_min")
                fovea_min = v;
            else if (key == "fovea_max")
                fovea_max = v;
        }
        skip();
        if (pos < text.size() && text[pos] == ',')
            ++pos;
    }
    if (!have_count || !have_sum || count <= 0 || int(hist.size()) != kBins
        || (!fovea_hist.empty() && int(fovea_hist.size()) != kBins)) {
        err = "incomplete statistics (count, log_sum and hist are required)";
        return false;
    }
    return true;
}

// ---- the operator table -----------------------------------------------

namespace {
struct OpInfo {
    ToneOp op;
    bool global;
    void (*fn)(const Luminance&, const ToneStats&, const ToneParams&, std::vector<float>&, int);
};
const OpInfo kOps[] = {
    {ToneOp::Linear, true, tmo::linear},
    {ToneOp::MaxWhite, true, tmo::maxwhite},
    {ToneOp::Contrast, true, tmo::contrast},
    {ToneOp::HighContrast, false, tmo::highcontrast},
    {ToneOp::Nonlinear, true, tmo::nonlinear},
    {ToneOp::Reinhard02, true, tmo::reinhard02},
    {ToneOp::Reinhard02Local, false, tmo::reinhard02_local},
    {ToneOp::Drago03, true, tmo::drago03},
    {ToneOp::Durand02, false, tmo::durand02},
    {ToneOp::Ward97, true, tmo::ward97},
};
const OpInfo& info(ToneOp op)
{
    for (const auto& o : kOps)
        if (o.op == op)
            return o;
    return kOps[0];
}
}  // namespace

bool tone_op_is_global(ToneOp op) { return info(op).global; }

std::vector<float> tone_scale(const Luminance& L, const ToneStats& s, const ToneParams& p,
                              int nthreads)
{
    std::vector<float> scale;
    info(p.op).fn(L, s, p, scale, nthreads);
    return scale;
}

ToneStats frame_stats(const ImageBuf& img, const float w[3], const ToneParams& p, bool fovea,
                      int nthreads, Luminance* L_out)
{
    Luminance L = luminance(img, w, nthreads);
    ToneStats s = compute_stats(L, p.common.scene_nits, nthreads);
    if (fovea || tone_needs_fovea(p.op))
        add_fovea_stats(s, L, p.common.scene_nits, p.ward97.fov);
    if (L_out)
        *L_out = std::move(L);
    return s;
}

bool read_stats(const std::vector<std::string>& paths, ToneStats& s, std::string& bad,
                std::string& err)
{
    s = ToneStats();
    for (const auto& f : paths) {
        bad = f;
        std::ifstream in(f);
        if (!in) {
            err = "cannot read the statistics file";
            return false;
        }
        std::stringstream ss;
        ss << in.rdbuf();
        ToneStats one;
        if (!one.from_json(ss.str(), err))
            return false;
        s.merge(one);
    }
    bad.clear();
    return true;
}

bool write_stats(const std::string& path, const ToneStats& s, std::string& err)
{
    if (!write_file_atomic(path, s.to_json(), err)) {
        err = "cannot write the statistics: " + err;
        return false;
    }
    return true;
}

bool tonemap(ImageBuf& dst, const ImageBuf& src, const ToneParams& p, const float w[3],
             const ToneStats* stats, ROI roi, int nthreads, const Luminance* given)
{
    if (!prep(dst, src, roi, 3, "tonemap"))
        return false;
    // The region alone: its luminance, its statistics (unless given).  A
    // region that is the whole image is mapped where it lies.
    const bool whole = roi == dst.roi();
    ImageBuf cut;
    if (!whole)
        cut = ImageBufAlgo::cut(dst, roi, nthreads);
    ImageBuf& region = whole ? dst : cut;
    Luminance computed;
    const bool reuse = whole && given && given->width == roi.width() && given->height == roi.height();
    if (!reuse)
        computed = luminance(region, w, nthreads);
    const Luminance& L = reuse ? *given : computed;
    ToneStats own;
    if (!stats) {
        own = compute_stats(L, p.common.scene_nits, nthreads);
        stats = &own;
    }
    apply_tone_scale(region, L, tone_scale(L, *stats, p, nthreads), p.common.saturation, nthreads);
    if (!whole)
        ImageBufAlgo::paste(dst, roi.xbegin, roi.ybegin, roi.zbegin, 0, region, {}, nthreads);
    return true;
}

void apply_tone_scale(ImageBuf& img, const Luminance& L, const std::vector<float>& scale,
                      double saturation, int nthreads)
{
    const ROI roi = img.roi();
    const int nch = img.nchannels();
    const float sat = float(saturation);
    ImageBufAlgo::parallel_image(roi, paropt(nthreads), [&](ROI r) {
        for (int y = r.ybegin; y < r.yend; ++y) {
            float* px = static_cast<float*>(img.pixeladdr(r.xbegin, y));
            size_t i = size_t(y - roi.ybegin) * L.width + (r.xbegin - roi.xbegin);
            for (int x = r.xbegin; x < r.xend; ++x, px += nch, ++i) {
                const double k = scale[i];
                for (int c = 0; c < 3; ++c) {
                    double v;
                    if (sat == 1.0f || !(L.Yr[i] > 0)) {
                        v = px[c] * k;
                    } else {  // C_out = (C_in / Y_in)^s * Y_out
                        double ratio = std::max(0.0, double(px[c]) / L.Yr[i]);
                        v = std::pow(ratio, double(sat)) * L.Yr[i] * k;
                    }
                    px[c] = std::isfinite(v) ? float(std::clamp(v, -3.0e38, 3.0e38)) : 0.0f;
                }
            }
        }
    });
}

}  // namespace hdrfilm
