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

}  // namespace hdrfilm
