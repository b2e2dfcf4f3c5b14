// A display encoding applied as its 3x3 matrix and a table of each
// channel's curve, where OCIO's optimised processor has that shape.
//
// The display colour spaces of the builtin and ACES configs encode as a
// matrix (with offset) followed by a curve per channel: the sRGB piecewise
// curve, Rec.1886's and gamma 2.2's powers, ST 2084 (PQ).  Debian's
// OpenColorIO 2.1 evaluates those curves with scalar powf (it is built
// without the SSE paths that OPTIMIZATION_FAST_LOG_EXP_POW selects):
// 26 % of hdrgamma's CPU over a stream of 2048x1024 frames (docs/color.md).  Where the processor is that
// shape, the matrix is applied here in OCIO's float arithmetic and each
// curve read from a table of OCIO's own values, interpolated linearly.
//
// The table: for |x| in [2^-32, 2^32), kMantissaBits of the float's
// mantissa index it (with the exponent and sign), so its knots are spaced
// 2^-8 of x apart; OCIO's smooth curves are then within about 5e-7 of x's
// value between knots (for x^(1/2.4), the error of linear interpolation
// is (h^2 / 8) |f''| with h = x / 256).  0, -0 and |x| outside the range
// take OCIO's value for the channel directly.  build() checks the result
// against OCIO's whole processor on probe colours (dark channels beside
// bright ones, where the matrix's small off-diagonal terms count, values
// across the range, negatives, zeros) and refuses the table if any code
// differs by more than kTolerance (of max(|code|, 1)), so the caller keeps
// OCIO's processor.
#pragma once

#include <OpenColorIO/OpenColorIO.h>

#include <cstdint>
#include <vector>

namespace hdrfilm {

namespace OCIO = OCIO_NAMESPACE;

class CurveTable {
public:
    static constexpr int kMantissaBits = 8;
    /// The largest difference from OCIO's processor build() accepts, of
    /// max(|code|, 1): an eighth of a 16-bit code step.
    static constexpr double kTolerance = 2e-6;

    /// From the transform `t` as `config` processes it with `opt`; false
    /// where its optimised ops are not a matrix (or none) then one or more
    /// per-channel curves, or where the table misses kTolerance on the
    /// probes.  `whole` is `t`'s CPU processor, the reference.
    bool build(const OCIO::ConstConfigRcPtr& config, const OCIO::ConstTransformRcPtr& t,
               OCIO::OptimizationFlags opt, const OCIO::ConstCPUProcessorRcPtr& whole);

    bool ok() const { return m_ok; }
    /// The probes' largest difference from OCIO (of max(|code|, 1)).
    double error() const { return m_error; }

    /// In place on the first three channels of float pixels, as OCIO's
    /// processor would be (apply_processor_rows' layout).
    void apply_rows(float* rows, int width, int nrows, int nch, int row_pixels) const;

private:
    float curve(int c, float x) const;
    float direct(int c, float x) const;  // OCIO's value for channel c at x

    bool m_ok = false;
    double m_error = 0;
    bool m_matrix = false;
    float m_m[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, m_off[3] = {0, 0, 0};
    std::vector<float> m_knots[3];  // [sign][knot], kKnots per sign
    float m_zero[3] = {0, 0, 0};
    OCIO::ConstCPUProcessorRcPtr m_curves;  // the per-channel part alone
};

}  // namespace hdrfilm
