// linear: out = rgb * 2^stops, the reference for every other operator.
#include "operators.h"

namespace hdrfilm::tmo {

void linear(const Luminance& L, const ToneStats&, const ToneParams& p, Scale& scale, int)
{
    scale.assign(L.Yr.size(), float(std::exp2(p.linear.exposure)));
}

}  // namespace hdrfilm::tmo

namespace hdrfilm {
HDRFILM_TONE_OP(tonemap_linear, ToneOp::Linear, linear, LinearParams)
}  // namespace hdrfilm
