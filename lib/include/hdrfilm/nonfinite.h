// The shared policy for NaN and Inf pixels (--nonfinite).
#pragma once

#include "hdrfilm/names.h"

#include <OpenImageIO/imagebuf.h>

#include <cstdint>
#include <string>

namespace hdrfilm {

enum class Nonfinite {
    Fix,    ///< replace by the mean of the finite values in the 3x3 neighbourhood
    Black,  ///< replace by 0
    Error,  ///< refuse the image
    Keep,   ///< leave as is
};

inline constexpr Name<Nonfinite> kNonfinitePolicies[] = {
    {Nonfinite::Fix, "fix"}, {Nonfinite::Black, "black"}, {Nonfinite::Error, "error"},
    {Nonfinite::Keep, "keep"}};

/// Number of pixels of `img` that hold a NaN or an Inf in any channel.
int64_t count_nonfinite(const OIIO::ImageBuf& img, int nthreads = 0);

/// Applies `policy` in place and returns the number of non-finite pixels
/// found (for Error and Keep nothing is changed).  A pixel with no finite
/// neighbour becomes 0 under Fix.
int64_t repair_nonfinite(OIIO::ImageBuf& img, Nonfinite policy, int nthreads = 0);

}  // namespace hdrfilm
