// Threading helpers shared by the library.
#pragma once

#include <OpenImageIO/parallel.h>

namespace hdrfilm {

/// Options for OIIO::parallel_for over rows or other coarse items: OIIO's
/// default `minitems` runs ranges shorter than 1024 items on one thread,
/// which for rows of an image is nearly always.
inline OIIO::paropt coarse(int nthreads)
{
    return OIIO::paropt(nthreads, OIIO::paropt::SplitDir::Y, 1);
}

}  // namespace hdrfilm
