// The last step of pbrt's imaging pipeline (hdrdither): map display-encoded
// values to the display's code range [0, max_value] (pbrt's
// maxDisplayValue), add dither, round to nearest and clamp.
#pragma once

#include "hdrfilm/names.h"

#include <OpenImageIO/imagebuf.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hdrfilm {

enum class DitherMethod { None, Uniform, TPDF, Ordered, BlueNoise, FloydSteinberg };

inline constexpr Name<DitherMethod> kDitherMethods[] = {
    {DitherMethod::None, "none"},           {DitherMethod::Uniform, "uniform"},
    {DitherMethod::TPDF, "tpdf"},           {DitherMethod::Ordered, "ordered"},
    {DitherMethod::BlueNoise, "bluenoise"}, {DitherMethod::FloydSteinberg, "floyd-steinberg"},
};
inline const char* dither_method_name(DitherMethod m) { return name_of(kDitherMethods, m); }

struct DitherParams {
    int max_value = 255;  ///< code value of display white (2^bits - 1)
    DitherMethod method = DitherMethod::BlueNoise;
    /// Noise amplitude in code values: pbrt adds 2*A*(U - 0.5), U uniform
    /// in [0,1).  tpdf adds two such terms; ordered and bluenoise use a
    /// threshold mask in place of U.  Unused by floyd-steinberg.
    float amplitude = 0.5f;
    uint64_t seed = 0;
};

/// A seed derived from a string (the output name): same name, same seed.
uint64_t seed_from_string(const std::string& s);

inline constexpr int kBlueNoiseSize = 64;

/// The project's blue-noise threshold mask, 64x64 ranks 0..4095, made by
/// Ulichney's void-and-cluster method (1993) on a torus, at build time.
const std::vector<uint16_t>& blue_noise_mask();

/// Makes that mask afresh (the build runs this; tests compare the two).
std::vector<uint16_t> make_blue_noise_mask();

/// ImageBufAlgo-shaped (algo.h): quantizes every channel of `src` within
/// `roi` (1.0 = max_value) to integer code values, stored in `dst` as float
/// q/max_value, exact for max_value < 2^24, so writing to an integer file
/// of 2^bits - 1 levels stores q itself.  Finite values in [0, max] out.
/// Errors ("dither: ...") on `dst`.
bool dither(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const DitherParams& p,
            OIIO::ROI roi = {}, int nthreads = 0);

}  // namespace hdrfilm
