// The rules every image algorithm of libhdrfilm follows (bloom, dither,
// tonemap, display_encode), stated once, as OIIO's ImageBufAlgo states its
// own (imagebufalgo.h, "ImageBufAlgo_intro"):
//
//   bool name(ImageBuf& dst, const ImageBuf& src, const Params& p, ...,
//             ROI roi = {}, int nthreads = 0);
//
// - Pixels: `src` holds float pixels in memory (what hdrfilm's readers
//   give).  Anything else is an error, never a silent conversion.
// - ROI: the region to process; undefined = all of `src`.  Pixels of `dst`
//   outside it are those of `src`.
// - In place: `dst` may be `src`.  Otherwise `dst` becomes a float copy of
//   `src` (size, channels, metadata) before the region is written.
// - Channels: in working order (channels.h): the colour first -- three,
//   or one for a luminance image (its first channel Y, or its only one) --
//   then alpha, then data.  Colour is what the function changes; alpha
//   only where it says so (dither quantizes it); data channels are copied
//   untouched.
// - nthreads: 0 = all cores (OIIO's "threads" attribute), 1 = the calling
//   thread only.  Results never depend on it.
// - Errors: false, with dst.geterror() = "name: what" (one line).
//   Functions that cannot fail return void.
//
// Functions that make no image -- readers, parsers, the colour config --
// instead return false and fill a `std::string& err` with a one-line reason
// that does not repeat the file name (the caller adds it).
#pragma once

#include <OpenImageIO/imagebuf.h>

namespace hdrfilm {

/// prep's flags: kPrepWritesAll, the algorithm writes every channel of
/// every pixel of `roi`, so when `roi` is the whole image `dst` only needs
/// `src`'s size and metadata, not its pixels (OIIO's IBAprep_NO_COPY_ROI_FULL).
enum PrepFlags { kPrepDefault = 0, kPrepWritesAll = 1 };

/// The checks and set-up every algorithm starts with (OIIO's IBAprep):
/// `src` initialised, float, in memory, with at least `min_channels`
/// channels (1 for the algorithms that take luminance images); `roi` made concrete (all of `src` when undefined, else clipped
/// to it, always all channels); `dst` made a float copy of `src` unless it
/// is `src`.  On failure returns false with "name: what" on `dst`.
bool prep(OIIO::ImageBuf& dst, const OIIO::ImageBuf& src, OIIO::ROI& roi, int min_channels,
          const char* name, int flags = kPrepDefault);

}  // namespace hdrfilm
