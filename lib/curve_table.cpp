// CurveTable (curve_table.h): OCIO's matrix-then-curves encodings as the
// matrix and a table of OCIO's own curve values.
#include "hdrfilm/curve_table.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

namespace hdrfilm {

namespace {

constexpr int kM = CurveTable::kMantissaBits;
constexpr int kExp = 32;                         // |x| in [2^-kExp, 2^kExp)
constexpr int kShift = 23 - kM;                  // the mantissa bits below a knot
constexpr uint32_t kFrac = (1u << kShift) - 1;   // those bits
constexpr uint32_t kLo = uint32_t(127 - kExp) << 23;  // the bits of 2^-kExp
constexpr uint32_t kSpan = uint32_t(2 * kExp) << 23;  // of the range, in bits
constexpr int kKnots = (2 * kExp << kM) + 1;     // per sign, the range's end too

inline uint32_t bits_of(float f)
{
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
}

inline float float_of(uint32_t u)
{
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
}

// Transforms that act on each channel alone (OCIO's per-channel ops).
bool per_channel(const OCIO::ConstTransformRcPtr& t)
{
    if (OCIO::DynamicPtrCast<const OCIO::ExponentTransform>(t)
        || OCIO::DynamicPtrCast<const OCIO::ExponentWithLinearTransform>(t)
        || OCIO::DynamicPtrCast<const OCIO::LogTransform>(t)
        || OCIO::DynamicPtrCast<const OCIO::LogAffineTransform>(t)
        || OCIO::DynamicPtrCast<const OCIO::LogCameraTransform>(t)
        || OCIO::DynamicPtrCast<const OCIO::RangeTransform>(t))
        return true;
    if (auto lut = OCIO::DynamicPtrCast<const OCIO::Lut1DTransform>(t))
        return lut->getHueAdjust() == OCIO::HUE_NONE;  // hue-restoring: not per channel
    return false;
}

}  // namespace

float CurveTable::direct(int c, float x) const
{
    float v[3] = {x, x, x};
    m_curves->applyRGB(v);
    return v[c];
}

inline float CurveTable::curve(int c, float x) const
{
    const uint32_t u = bits_of(x);
    const uint32_t o = (u & 0x7fffffffu) - kLo;  // wraps below the range
    if (o < kSpan) {
        const float* k = m_knots[c].data() + size_t(u >> 31) * kKnots + (o >> kShift);
        const float f = float(o & kFrac) * (1.0f / float(kFrac + 1));
        return k[0] + f * (k[1] - k[0]);
    }
    return u == 0 ? m_zero[c] : direct(c, x);
}

bool CurveTable::build(const OCIO::ConstConfigRcPtr& config, const OCIO::ConstTransformRcPtr& t,
                       OCIO::OptimizationFlags opt, const OCIO::ConstCPUProcessorRcPtr& whole)
{
    m_ok = false;
    m_error = 0;
    if (!whole || whole->isNoOp())
        return false;
    OCIO::GroupTransformRcPtr ops, curves = OCIO::GroupTransform::Create();
    try {
        ops = config->getProcessor(t)
                  ->getOptimizedProcessor(OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32, opt)
                  ->createGroupTransform();
    } catch (const OCIO::Exception&) {
        return false;
    }
    // The ops: matrices first (composed), then per-channel curves alone.
    double m[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, off[3] = {0, 0, 0};
    m_matrix = false;
    int ncurves = 0;
    for (int i = 0; i < ops->getNumTransforms(); ++i) {
        OCIO::ConstTransformRcPtr op = ops->getTransform(i);
        if (auto mt = OCIO::DynamicPtrCast<const OCIO::MatrixTransform>(op)) {
            if (ncurves || mt->getDirection() != OCIO::TRANSFORM_DIR_FORWARD)
                return false;
            double a[16], b[4];
            mt->getMatrix(a);
            mt->getOffset(b);
            if (a[3] != 0 || a[7] != 0 || a[11] != 0)
                return false;  // alpha into colour
            double mm[9], oo[3];
            for (int r = 0; r < 3; ++r) {
                for (int c = 0; c < 3; ++c)
                    mm[3 * r + c] = a[4 * r] * m[c] + a[4 * r + 1] * m[3 + c] + a[4 * r + 2] * m[6 + c];
                oo[r] = a[4 * r] * off[0] + a[4 * r + 1] * off[1] + a[4 * r + 2] * off[2] + b[r];
            }
            std::copy(mm, mm + 9, m);
            std::copy(oo, oo + 3, off);
            m_matrix = true;
        } else if (per_channel(op)) {
            curves->appendTransform(op->createEditableCopy());
            ++ncurves;
        } else {
            return false;
        }
    }
    if (!ncurves)
        return false;  // a matrix alone: OCIO's own is as fast
    for (int i = 0; i < 9; ++i)
        m_m[i] = float(m[i]);
    for (int i = 0; i < 3; ++i)
        m_off[i] = float(off[i]);
    try {
        m_curves = config->getProcessor(curves)->getOptimizedCPUProcessor(
            OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32, opt);
    } catch (const OCIO::Exception&) {
        return false;
    }
    // The knots, both signs, through OCIO's curves at once (grey pixels:
    // each channel's curve at the same x).
    std::vector<float> grey(size_t(2) * kKnots * 3);
    for (int s = 0; s < 2; ++s)
        for (int i = 0; i < kKnots; ++i) {
            const float x = float_of((kLo + (uint32_t(i) << kShift)) | (s ? 0x80000000u : 0u));
            float* p = &grey[(size_t(s) * kKnots + size_t(i)) * 3];
            p[0] = p[1] = p[2] = x;
        }
    OCIO::PackedImageDesc desc(grey.data(), long(grey.size() / 3), 1, 3);
    m_curves->apply(desc);
    // (A curve that is not finite somewhere in the range, such as a log
    // of the negatives, is left to OCIO.)
    for (float v : grey)
        if (!std::isfinite(v))
            return false;
    for (int c = 0; c < 3; ++c) {
        m_knots[c].resize(size_t(2) * kKnots);
        for (size_t k = 0; k < m_knots[c].size(); ++k)
            m_knots[c][k] = grey[k * 3 + size_t(c)];
        m_zero[c] = direct(c, 0.0f);
    }
    // The probes, against the whole processor.
    std::vector<float> probe;
    std::mt19937_64 rng;  // the default seed: the same probes every build
    auto uniform = [&rng] { return double(rng() >> 11) * 0x1p-53; };  // [0, 1)
    for (int i = 0; i <= 1024; ++i)  // a grey ramp over [0, 1.5]
        for (int c = 0; c < 3; ++c)
            probe.push_back(1.5f * float(i) / 1024);
    for (int i = 0; i < 4096; ++i)
        for (int c = 0; c < 3; ++c) {
            const double r = uniform(), e = -24 + 36 * uniform();
            // 1 in 20 exactly 0, 1 in 10 negative, else 2^e, e in [-24, 12)
            probe.push_back(r < 0.05 ? 0.0f : float((r < 0.15 ? -1 : 1) * std::exp2(e)));
        }
    std::vector<float> want = probe, got = probe;
    const int n = int(probe.size() / 3);
    OCIO::PackedImageDesc wd(want.data(), n, 1, 3);
    whole->apply(wd);
    apply_rows(got.data(), n, 1, 3, n);
    for (size_t k = 0; k < got.size(); ++k) {
        const double e = std::abs(double(got[k]) - want[k]) / std::max(1.0, std::abs(double(want[k])));
        // (NaN, from either side alone or both: refused.)
        m_error = std::max(m_error, std::isfinite(e) ? e : HUGE_VAL);
    }
    m_ok = m_error <= kTolerance;
    return m_ok;
}

void CurveTable::apply_rows(float* rows, int width, int nrows, int nch, int row_pixels) const
{
    for (int y = 0; y < nrows; ++y) {
        float* p = rows + size_t(y) * size_t(row_pixels) * size_t(nch);
        for (int x = 0; x < width; ++x, p += nch) {
            float r = p[0], g = p[1], b = p[2];
            if (m_matrix) {  // as OCIO's matrix renderer: float, row by row
                const float* a = m_m;
                const float r2 = a[0] * r + a[1] * g + a[2] * b + m_off[0];
                const float g2 = a[3] * r + a[4] * g + a[5] * b + m_off[1];
                const float b2 = a[6] * r + a[7] * g + a[8] * b + m_off[2];
                r = r2, g = g2, b = b2;
            }
            p[0] = curve(0, r), p[1] = curve(1, g), p[2] = curve(2, b);
        }
    }
}

}  // namespace hdrfilm
