// Threading helpers shared by the library.
#pragma once

#include <OpenImageIO/parallel.h>

#include <cstdint>

namespace hdrfilm {

/// Options for OIIO::parallel_for over rows or other coarse items: OIIO's
/// default `minitems` runs ranges shorter than 1024 items on one thread,
/// which for rows of an image is nearly always.
inline OIIO::paropt coarse(int nthreads)
{
    return OIIO::paropt(nthreads, OIIO::paropt::SplitDir::Y, 1);
}

/// f(i) for every i in [begin, end), rows (or other coarse items) shared out
/// among `nthreads` threads (0 = all) by OIIO's thread pool.
template <class F> void parallel_rows(int64_t begin, int64_t end, int nthreads, F&& f)
{
    OIIO::parallel_for(begin, end, [&](int64_t i) { f(i); }, coarse(nthreads));
}

/// f(b0, b1) for chunks [b0, b1) of [begin, end) shared out the same way:
/// for loops that need scratch, made once per chunk.  (Scratch made
/// thread_local instead lives on in the pool's threads after the caller,
/// which LeakSanitizer reports as a leak.)
template <class F> void parallel_chunks(int64_t begin, int64_t end, int nthreads, F&& f)
{
    OIIO::parallel_for_chunked(begin, end, 0, [&](int64_t b0, int64_t b1) { f(b0, b1); },
                               coarse(nthreads));
}

}  // namespace hdrfilm
