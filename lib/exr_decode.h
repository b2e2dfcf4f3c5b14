// The pixels of the commonest scanline OpenEXR files, decoded here: ZIP and
// ZIPS with libdeflate, and uncompressed (the stream between the tools).
//
// Why not OpenEXR's own decoder: OpenEXR 3.1 (Debian 12's) inflates with
// zlib, which takes about twice libdeflate's time on the same chunks (a
// 2048x1024 float RGB frame: 157 ms against 77 ms of one core), and ZIP is
// the compression studios write most.  OpenEXR 3.2 moved to libdeflate for
// the same reason.  An uncompressed frame is only a reordering of bytes,
// yet OIIO 2.4's read of one from memory, through OpenEXR's core library,
// takes about 1.7 times the CPU of the loop here (docs/formats.md,
// "Reading"), and every tool after the first reads one such frame per
// frame.  Only the
// common layout is decoded here; anything else is left to OIIO and
// OpenEXR, and so is every irregular file: this decoder only says "not
// mine", and the caller reads the file through OIIO, which reports what is
// wrong with it.
#pragma once

#include <OpenImageIO/imageio.h>

#include <cstddef>

namespace hdrfilm::exr {

/// Decodes the pixels of the single-part scanline OpenEXR file `bytes`
/// (all of it, `size` bytes), uncompressed, ZIP or ZIPS, whose channels are
/// HALF or FLOAT, unsubsampled, into `pixels`: float, interleaved in the
/// order of `spec`'s channels (OIIO's spec of the same file; channels are
/// matched by name), rows of spec.width.  False, with nothing promised
/// about `pixels`, when the file is not of that kind or anything in it is
/// not as the layout says (the caller then reads it through OIIO).
bool decode_scanlines(const unsigned char* bytes, size_t size, const OIIO::ImageSpec& spec,
                      float* pixels, int nthreads);

/// Undoes ZIP's predictor and byte split (exr_decode.cpp): `in` (`n`
/// bytes, as inflated; overwritten) into `out`.  Exposed for its test
/// against the plain loop.
void unpredict(unsigned char* in, size_t n, unsigned char* out);

}  // namespace hdrfilm::exr
