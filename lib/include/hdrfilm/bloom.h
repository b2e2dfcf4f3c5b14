// The glow filter of pbrt's imaging pipeline (hdrbloom; lib/bloom/).
//
// Kernel f(r) = (1 - r/d)^4 for r < d, 0 beyond, r in pixels.  Each output
// pixel is the f-weighted mean of the other pixels (the centre is left out
// unless include_center), normalised by the weights that fall inside the
// image, so borders are neither darkened nor brightened:
//   bloom(p) = sum_{q != p} f(|p-q|) S(q) / sum_{q != p} f(|p-q|),
//   out = (1 - w) in + w bloom,
// S the input (or, with a threshold T, each pixel's excess above T in
// relative luminance, S = in max(0, Y - T) / Y, added: out = in + w bloom).
//
// The functions follow the rules of algo.h (float pixels in memory, ROI,
// in place, nthreads, "name: what" errors), with one more: the glow is
// always that of all of `src`, whatever the ROI.
#pragma once

#include "hdrfilm/names.h"

#include <OpenImageIO/imagebuf.h>

namespace hdrfilm {

enum class BloomMethod { Direct, FFT, Fast, Auto };

/// --method's names.
inline constexpr Name<BloomMethod> kBloomMethods[] = {{BloomMethod::Direct, "direct"},
                                                      {BloomMethod::FFT, "fft"},
                                                      {BloomMethod::Fast, "fast"},
                                                      {BloomMethod::Auto, "auto"}};

struct BloomParams {
    double radius = 0.2;     ///< d as a fraction of max(width, height) / 2 (pbrt's)
    double radius_px = -1;   ///< if >= 0: d in pixels, overriding radius
    double weight = 0.2;     ///< w (pbrt exrtotiff's default)
    bool include_center = false;
    double threshold = -1;   ///< T in relative luminance; < 0 = off (every pixel glows)
    BloomMethod method = BloomMethod::Auto;
    double tolerance = 1e-3; ///< per-pixel error allowed, relative to the mean luminance: fast's factor follows it, auto checks it
    float luma[3] = {0.212671f, 0.715160f, 0.072169f};  ///< for the threshold
};

/// d in pixels for an image of w x h.
double bloom_radius_px(const BloomParams& p, int w, int h);

struct BloomReport {
    BloomMethod used = BloomMethod::Direct;
    int factor = 1;          ///< fast: the reduction factor
    int splatted = 0;        ///< fft, fast: bright pixels summed directly over the disc
    int near = 0;            ///< fast: pixels whose near field is corrected exactly
    double checked_error = 0;  ///< auto: largest sampled error / mean luminance
};

/// `dst` = the bloomed `src`, by p.method, in `roi` (the first three
/// channels glow; others, such as alpha, are copied).  False, with
/// "bloom: what" on `dst`, unless `src` has float pixels in memory and at
/// least 3 channels.
bool bloom(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, const BloomParams& p,
           BloomReport* report = nullptr, OIIO::ROI roi = {}, int nthreads = 0);

/// The glow image alone (before blending), by `method`, auto included (it
/// chooses as in bloom()); fast at `fast_factor` when > 0, else its own.
/// Otherwise as bloom(), errors "bloom_glow: what".  For tests and
/// benchmarks.
bool bloom_glow(OIIO::ImageBuf& glow, const OIIO::ImageBuf& src, const BloomParams& p,
                BloomMethod method, int fast_factor = 0, BloomReport* report = nullptr,
                OIIO::ROI roi = {}, int nthreads = 0);

/// bloom() keeps its working planes (the source and the glow, some six
/// times the colour's floats) for the next frame of a stream, which then
/// pays no fresh pages.  This gives them back; the next call allocates
/// afresh, as the first of a process does.
void bloom_release();

}  // namespace hdrfilm
