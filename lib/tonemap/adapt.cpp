// Temporal adaptation for a stream of frames (hdrtonemap --adapt-frames N).
//
// The model: the eye's adaptation luminance follows the scene with an
// exponential decay (Krawczyk, Myszkowski & Seidel, "Perceptual effects in
// real-time tone mapping", SCCG 2005, eq. 5, after Durand & Dorsey 2000):
//   La(i) = La(i-1) + (Lw(i) - La(i-1)) (1 - e^(-T/tau)),
// here per frame, T = 1 frame and tau = N frames, taken in the log domain
// (the log-average is a geometric mean, so its logarithm is what averages):
//   ln La(i) = ln La(i-1) + alpha (ln Lw(i) - ln La(i-1)),  alpha = 1 - e^(-1/N),
// starting from frame 1's own.  The same recursion carries the minimum, the
// maximum (white), the share of black pixels, and every percentile: each
// frame's distribution of log10 Y is held as its quantile function at
// kQuantiles levels and those are averaged level by level, so that
// percentile p of the adapted statistics is the moving average of the
// frames' percentile p (within the histogram's 0.005-decade bins).  ward97's
// foveal histogram is carried the same way.
#include "hdrfilm/tonemap.h"

#include <algorithm>
#include <cmath>

namespace hdrfilm {

namespace {

constexpr int kQuantiles = 1024;
constexpr double kStep = (ToneStats::kLogHi - ToneStats::kLogLo) / ToneStats::kBins;

// log10 Y at the centre of each of kQuantiles equal shares of the mass in
// `hist` (a histogram of log10 Y over ToneStats' bins), linear within bins.
std::vector<double> quantiles(const std::vector<double>& hist)
{
    std::vector<double> q(kQuantiles, ToneStats::kLogLo);
    double total = 0;
    for (double h : hist)
        total += h;
    if (total <= 0)
        return q;
    double acc = 0;
    size_t bin = 0;
    for (int k = 0; k < kQuantiles; ++k) {
        const double want = (k + 0.5) / kQuantiles * total;
        while (bin + 1 < hist.size() && acc + hist[bin] < want)
            acc += hist[bin++];
        const double t = hist[bin] > 0 ? std::clamp((want - acc) / hist[bin], 0.0, 1.0) : 0.0;
        q[k] = ToneStats::kLogLo + (double(bin) + t) * kStep;
    }
    return q;
}

// The histogram whose quantile function is `q`, holding `mass` in all.
std::vector<double> histogram(const std::vector<double>& q, double mass)
{
    std::vector<double> h(ToneStats::kBins, 0.0);
    for (double v : q) {
        const int bin = std::clamp(int(std::floor((v - ToneStats::kLogLo) / kStep)), 0,
                                   ToneStats::kBins - 1);
        h[bin] += mass / kQuantiles;
    }
    return h;
}

double safe_log(double v) { return std::log(std::max(v, ToneStats::kDelta * 1e-6)); }

}  // namespace

ToneAdaptation::ToneAdaptation(double frames) : m_alpha(1 - std::exp(-1 / frames)) {}

ToneStats ToneAdaptation::next(const ToneStats& own)
{
    const double a = m_first ? 1.0 : m_alpha;
    auto follow = [a](double& state, double target) { state += a * (target - state); };
    const double n = double(std::max<int64_t>(own.count, 1));
    follow(m_mean_ln, own.count > 0 ? own.log_sum / n : std::log(ToneStats::kDelta));
    follow(m_ln_min, safe_log(own.ymin));
    follow(m_ln_max, safe_log(own.ymax));
    follow(m_zero_share, own.count > 0 ? double(own.zeros) / n : 0.0);
    if (m_q.empty())
        m_q.assign(kQuantiles, ToneStats::kLogLo);
    if (!own.hist.empty()) {
        std::vector<double> q = quantiles(own.hist);
        for (int k = 0; k < kQuantiles; ++k)
            follow(m_q[k], q[k]);
    }
    const bool fovea = !own.fovea_hist.empty();
    if (fovea) {
        if (m_fq.empty())
            m_fq.assign(kQuantiles, ToneStats::kLogLo);
        std::vector<double> q = quantiles(own.fovea_hist);
        for (int k = 0; k < kQuantiles; ++k)
            follow(m_fq[k], q[k]);
        follow(m_ln_fmin, safe_log(own.fovea_min));
        follow(m_ln_fmax, safe_log(own.fovea_max));
    }
    m_first = false;

    ToneStats s;
    s.count = own.count;
    s.log_sum = m_mean_ln * double(own.count);
    s.ymin = own.ymin > 0 ? std::exp(m_ln_min) : 0.0;
    s.ymax = own.ymax > 0 ? std::exp(m_ln_max) : 0.0;
    s.zeros = int64_t(std::llround(m_zero_share * double(own.count)));
    if (!own.hist.empty())
        s.hist = histogram(m_q, double(s.count - s.zeros));
    if (fovea) {
        s.fovea_count = own.fovea_count;
        s.fovea_min = own.fovea_min > 0 ? std::exp(m_ln_fmin) : 0.0;
        s.fovea_max = own.fovea_max > 0 ? std::exp(m_ln_fmax) : 0.0;
        s.fovea_hist = histogram(m_fq, double(own.fovea_count));
    }
    return s;
}

}  // namespace hdrfilm
