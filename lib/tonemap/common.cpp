// The common model of tone reproduction: luminance, shot statistics, the
// operator table, and applying a scale.  See tonemap.h and docs/tonemap.md.
#include "hdrfilm/algo.h"
#include "hdrfilm/channels.h"
#include "hdrfilm/imageio.h"
#include "hdrfilm/parallel.h"
#include "operators.h"

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/strutil.h>
#include <nlohmann/json.hpp>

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
    const bool grey = colour_channels(img.spec()) == 1;  // a luminance image: Yr is its Y
    std::mutex m;
    struct Dark {
        int64_t i;
        float neg, mag;
        bool operator<(const Dark& o) const { return i < o.i; }
    };
    std::vector<Dark> dark;
    ImageBufAlgo::parallel_image(roi, paropt(nthreads), [&](ROI r) {
        std::vector<Dark> part;
        for (int y = r.ybegin; y < r.yend; ++y) {
            const float* p = static_cast<const float*>(img.pixeladdr(r.xbegin, y));
            const size_t row = size_t(y - roi.ybegin) * L.width + (r.xbegin - roi.xbegin);
            float* out = &L.Yr[row];
            for (int x = r.xbegin; x < r.xend; ++x, p += nch) {
                // In double: rgb near FLT_MAX must not overflow to Inf.
                double Y = grey ? double(p[0])
                                : double(w[0]) * p[0] + double(w[1]) * p[1] + double(w[2]) * p[2];
                *out++ = Y > 0 ? float(std::min(Y, 3.0e38)) : 0.0f;  // NaN, negatives -> 0
                if (!(Y > 0)) {  // no luminance: is any channel non-zero?
                    const float mag = grey ? std::abs(p[0])
                                           : std::max({std::abs(p[0]), std::abs(p[1]), std::abs(p[2])});
                    if (mag > 0 && std::isfinite(mag))
                        part.push_back({int64_t(row) + (x - r.xbegin),
                                        float(std::min(-Y, 3.0e38)), mag});
                }
            }
        }
        if (!part.empty()) {
            std::lock_guard<std::mutex> lock(m);
            dark.insert(dark.end(), part.begin(), part.end());
        }
    });
    std::sort(dark.begin(), dark.end());  // the same order whatever the threads
    L.dark.reserve(dark.size());
    L.dark_neg.reserve(dark.size());
    L.dark_mag.reserve(dark.size());
    for (const Dark& d : dark)
        L.dark.push_back(d.i), L.dark_neg.push_back(d.neg), L.dark_mag.push_back(d.mag);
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

ToneStats compute_stats(const Luminance& L, double K, int nthreads, bool histogram)
{
    ToneStats s;
    if (histogram)
        s.hist.assign(ToneStats::kBins, 0.0);
    std::mutex m;
    double ymin = std::numeric_limits<double>::infinity();
    parallel_for_chunked(0, int64_t(L.Yr.size()), 1 << 16, [&](int64_t b, int64_t e) {
        ToneStats part;
        if (histogram)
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
            if (histogram)
                hist_add(part.hist, part.zeros, Y);
        }
        std::lock_guard<std::mutex> lock(m);
        s.log_sum += lsum;
        ymin = std::min(ymin, lmin);
        s.ymax = std::max(s.ymax, lmax);
        s.zeros += part.zeros;
        for (size_t i = 0; i < s.hist.size(); ++i)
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

// ---- JSON (nlohmann-json): the statistics file ------------------------
//
// One object, one member a line, in this order (docs/tonemap.md):
//   format "hdrfilm-tonestats 1", count, log_sum, log_average, min, max,
//   p50, p90, p99, p99.9, zeros, hist_log10 [lo, hi, bins], hist [bins],
//   and, with the ward97 histogram, fovea_count, fovea_min, fovea_max,
//   fovea_hist.
// Read back: count, log_sum, min, max and hist are required (the operators
// use min and max: without them a file read as if its largest pixel were 0);
// log_average and the percentiles are for people and are recomputed.

namespace {

using Json = nlohmann::ordered_json;

// Pixel counts read from a file: whole numbers up to 2^40 (a trillion
// pixels a frame), so that merging many files cannot overflow int64.
constexpr int64_t kMaxCount = int64_t(1) << 40;

bool json_count(const Json& v, int64_t& out)
{
    if (!v.is_number_integer())
        return false;
    const int64_t c = v.get<int64_t>();
    if (v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(kMaxCount))
        return false;
    if (c < 0 || c > kMaxCount)
        return false;
    out = c;
    return true;
}

bool json_real(const Json& v, double& out)
{
    if (!v.is_number())
        return false;
    out = v.get<double>();
    return std::isfinite(out);
}

// A histogram: kBins counts, each finite and >= 0.
bool json_hist(const Json& v, std::vector<double>& out)
{
    if (!v.is_array() || v.size() != size_t(ToneStats::kBins))
        return false;
    out.resize(v.size());
    for (size_t i = 0; i < v.size(); ++i)
        if (!json_real(v[i], out[i]) || out[i] < 0 || out[i] > double(kMaxCount))
            return false;
    return true;
}

// Numbers as the file has always spelled them: whole ones (the bins'
// counts) without a fraction ("0", not "0.0"), others to the digit that
// reads back the same double.
Json json_numbers(const std::vector<double>& v)
{
    Json a = Json::array();
    for (double x : v)
        if (x == std::floor(x) && std::abs(x) < 9007199254740992.0)
            a.push_back(int64_t(x));
        else
            a.push_back(x);
    return a;
}

}  // namespace

std::string ToneStats::to_json() const
{
    Json j;
    j["format"] = "hdrfilm-tonestats 1";
    j["count"] = count;
    j["log_sum"] = log_sum;
    j["log_average"] = log_average();
    j["min"] = ymin;
    j["max"] = ymax;
    j["p50"] = percentile(50);
    j["p90"] = percentile(90);
    j["p99"] = percentile(99);
    j["p99.9"] = percentile(99.9);
    j["zeros"] = zeros;
    j["hist_log10"] = json_numbers({kLogLo, kLogHi, double(kBins)});
    j["hist"] = json_numbers(hist);
    if (!fovea_hist.empty()) {
        j["fovea_count"] = fovea_count;
        j["fovea_min"] = fovea_min;
        j["fovea_max"] = fovea_max;
        j["fovea_hist"] = json_numbers(fovea_hist);
    }
    // One member a line, each value compact (dump(2) would put every
    // histogram bin on a line of its own).
    std::string s = "{\n";
    for (auto it = j.begin(); it != j.end(); ++it)
        s += "  " + Json(it.key()).dump() + ": " + it.value().dump() + (std::next(it) == j.end() ? "\n" : ",\n");
    return s + "}\n";
}

bool ToneStats::from_json(const std::string& text, std::string& err)
{
    *this = ToneStats();
    const Json j = Json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) {
        err = "malformed statistics file (not JSON)";
        return false;
    }
    if (!j.is_object()) {
        err = "not a statistics file (expected a JSON object)";
        return false;
    }
    if (j.contains("format")
        && !(j.at("format").is_string() && j.at("format").get<std::string>() == "hdrfilm-tonestats 1")) {
        err = "not an hdrfilm statistics file";
        return false;
    }
    if (j.contains("hist_log10")) {
        const Json& h = j.at("hist_log10");
        if (!(h.is_array() && h.size() == 3 && h[0].is_number() && h[1].is_number()
              && h[2].is_number() && h[0].get<double>() == kLogLo && h[1].get<double>() == kLogHi
              && h[2].get<double>() == kBins)) {
            err = "histogram layout differs from this version's";
            return false;
        }
    }
    if (!j.contains("count") || !j.contains("log_sum") || !j.contains("min") || !j.contains("max")
        || !j.contains("hist")) {
        err = "incomplete statistics (count, log_sum, min, max and hist are required)";
        return false;
    }
    // Each member: read when present, and then it must be well formed.
    struct Member {
        const char* key;
        bool ok;
    };
    const Member members[] = {
        {"count", json_count(j.at("count"), count) && count > 0},
        {"log_sum", json_real(j.at("log_sum"), log_sum)},
        {"min", json_real(j.at("min"), ymin)},
        {"max", json_real(j.at("max"), ymax)},
        {"zeros", !j.contains("zeros") || json_count(j.at("zeros"), zeros)},
        {"hist", json_hist(j.at("hist"), hist)},
        {"fovea_count", !j.contains("fovea_count") || json_count(j.at("fovea_count"), fovea_count)},
        {"fovea_min", !j.contains("fovea_min") || json_real(j.at("fovea_min"), fovea_min)},
        {"fovea_max", !j.contains("fovea_max") || json_real(j.at("fovea_max"), fovea_max)},
        {"fovea_hist", !j.contains("fovea_hist") || json_hist(j.at("fovea_hist"), fovea_hist)},
    };
    for (const Member& m : members)
        if (!m.ok) {
            *this = ToneStats();
            err = std::string("malformed '") + m.key + "' in the statistics";
            return false;
        }
    if (!consistent(err)) {
        *this = ToneStats();
        err = "inconsistent statistics: " + err;
        return false;
    }
    return true;
}

// What the members mean, checked against each other (compute_stats): the
// bins and the zeros count every pixel; each of the count terms of log_sum
// is ln(delta + Y) with 0 <= Y <= max; min <= max; min and max in the
// lowest and highest occupied bins.  Tolerances: merged files sum whole numbers exactly;
// ToneAdaptation's bins are shares of a mass (not whole, the sum within
// rounding); fast_log is within 7.6e-6 and fast_log10 within 3.8e-6 of
// the exact logarithm.
bool ToneStats::consistent(std::string& err) const
{
    using Strutil::fmt::format;
    const double n = double(count);
    auto total = [](const std::vector<double>& h) {
        double t = 0;
        for (double v : h)
            t += v;
        return t;
    };
    const double binned = total(hist) + double(zeros);
    if (std::abs(binned - n) > 0.5 + 1e-9 * n) {
        err = format("the histogram and 'zeros' hold {:.17g} pixels, 'count' says {}", binned, count);
        return false;
    }
    if (ymin < 0 || ymax < 0) {
        err = format("negative 'min' or 'max' ({:.17g}, {:.17g})", ymin, ymax);
        return false;
    }
    if (ymin > ymax) {
        err = format("'min' ({:.17g}) exceeds 'max' ({:.17g})", ymin, ymax);
        return false;
    }
    // The mean of ln(delta + Y): at least ln(delta) (Y >= 0), at most
    // ln(delta + max).
    const double mean = log_sum / n, tol = 1e-5;
    const double lo = std::log(kDelta), hi = std::log(kDelta + ymax);
    if (!(mean >= lo - tol && mean <= hi + tol)) {
        err = format("'log_sum' / 'count' = {:.17g} is not a mean of ln({} + Y) for Y in [0, "
                     "{:.17g}] (between {:.9g} and {:.9g})",
                     mean, kDelta, ymax, lo, hi);
        return false;
    }
    // The largest pixel lies in the highest occupied bin and the smallest
    // positive one in the lowest (unless beyond the histogram's range: the
    // last bin holds what is above it, zeros what is below).  One bin of
    // slack: ToneAdaptation averages min and max and the histogram's
    // quantiles separately, each within a bin of the other.
    const double step = (kLogHi - kLogLo) / kBins, slack = step + 1e-5;
    int first = -1, last = -1;
    for (int i = 0; i < int(hist.size()); ++i)
        if (hist[i] > 0)
            last = i, first = first < 0 ? i : first;
    auto bin_range = [&](int i) {
        return format("[{:.9g}, {:.9g})", std::pow(10.0, kLogLo + i * step),
                      std::pow(10.0, kLogLo + (i + 1) * step));
    };
    if (first >= 0) {
        const double l = ymax > 0 ? std::log10(ymax) : -HUGE_VAL;
        if (!(l >= kLogLo + last * step - slack
              && (last == kBins - 1 || l <= kLogLo + (last + 1) * step + slack))) {
            err = format("'max' ({:.17g}) is not in the histogram's highest occupied bin {}", ymax,
                         bin_range(last));
            return false;
        }
    }
    if (first >= 0) {
        const double l = ymin > 0 ? std::log10(ymin) : -HUGE_VAL;
        if (!(ymin > 0 && l <= kLogLo + (first + 1) * step + slack
              && (l < kLogLo || l >= kLogLo + first * step - slack))) {
            err = format("'min' ({:.17g}) is not in the histogram's lowest occupied bin {}", ymin,
                         bin_range(first));
            return false;
        }
    }
    if (!fovea_hist.empty()) {
        // Its black pixels are not stored: the bins hold at most fovea_count.
        const double f = total(fovea_hist);
        if (f > double(fovea_count) + 0.5 + 1e-9 * double(fovea_count)) {
            err = format("the ward97 histogram holds {:.17g} pixels, 'fovea_count' says {}", f,
                         fovea_count);
            return false;
        }
        if (fovea_min < 0 || fovea_min > fovea_max) {
            err = format("'fovea_min' ({:.17g}) is negative or exceeds 'fovea_max' ({:.17g})",
                         fovea_min, fovea_max);
            return false;
        }
    }
    return true;
}

// ---- the operator table -----------------------------------------------

namespace {
struct OpInfo {
    ToneOp op;
    bool global;
    void (*fn)(const Luminance&, const ToneStats&, const ToneParams&, std::vector<float>&, int);
    // Peak memory of `hdrtonemap --op` above the start-up, in float RGB
    // copies of its frame (the input included), measured on 2048x1024
    // (docs/scale.md) and rounded up: what --max-memory weighs.
    double frame_copies;
};
const OpInfo kOps[] = {
    {ToneOp::Linear, true, tmo::linear, 2},
    {ToneOp::MaxWhite, true, tmo::maxwhite, 2},
    {ToneOp::Contrast, true, tmo::contrast, 2},
    {ToneOp::HighContrast, false, tmo::highcontrast, 4},
    {ToneOp::Nonlinear, true, tmo::nonlinear, 2},
    {ToneOp::Reinhard02, true, tmo::reinhard02, 2},
    {ToneOp::Reinhard02Local, false, tmo::reinhard02_local, 4},
    {ToneOp::Drago03, true, tmo::drago03, 2},
    {ToneOp::Durand02, false, tmo::durand02, 3},
    {ToneOp::Ward97, true, tmo::ward97, 2},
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

double tone_frame_copies(ToneOp op) { return info(op).frame_copies; }

std::vector<float> tone_scale(const Luminance& L, const ToneStats& s, const ToneParams& p,
                              int nthreads)
{
    std::vector<float> scale;
    info(p.op).fn(L, s, p, scale, nthreads);
    return scale;
}

ToneStats frame_stats(const ImageBuf& img, const float w[3], const ToneParams& p, bool all,
                      int nthreads, Luminance* L_out)
{
    Luminance L = luminance(img, w, nthreads);
    ToneStats s = compute_stats(L, p.common.scene_nits, nthreads, all || tone_needs_histogram(p));
    if (all || tone_needs_fovea(p.op))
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
    if (!prep(dst, src, roi, 1, "tonemap"))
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
        own = compute_stats(L, p.common.scene_nits, nthreads, tone_needs_histogram(p));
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
    const int nch = img.nchannels(), ncolour = colour_channels(img.spec());
    const float sat = float(saturation);
    ImageBufAlgo::parallel_image(roi, paropt(nthreads), [&](ROI r) {
        for (int y = r.ybegin; y < r.yend; ++y) {
            float* px = static_cast<float*>(img.pixeladdr(r.xbegin, y));
            size_t i = size_t(y - roi.ybegin) * L.width + (r.xbegin - roi.xbegin);
            if (sat == 1.0f) {  // out = rgb * scale: the common case, without the branch
                for (int x = r.xbegin; x < r.xend; ++x, px += nch, ++i) {
                    const double k = scale[i];
                    for (int c = 0; c < ncolour; ++c) {
                        const double v = px[c] * k;
                        px[c] = std::isfinite(v) ? float(std::clamp(v, -3.0e38, 3.0e38)) : 0.0f;
                    }
                }
                continue;
            }
            for (int x = r.xbegin; x < r.xend; ++x, px += nch, ++i) {
                const double k = scale[i];
                for (int c = 0; c < ncolour; ++c) {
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
