// Shared by the fuzz targets (tests/fuzz/fuzz_*.cpp).  Each defines
// LLVMFuzzerTestOneInput; built with clang's libFuzzer (make fuzz), or with
// replay.cpp as a plain program that runs its corpus (ctest).
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace hdrfilm::fuzz {

// A descriptor at end of input: the readers take the whole input as the
// bytes "already read" (their prefix), then find the end of the stream.
inline int eof_fd()
{
    static const int fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    return fd;
}

// A property the parser promises; a violation is a finding like a crash.
#define FUZZ_CHECK(cond)                                                                  \
    do {                                                                                  \
        if (!(cond)) {                                                                    \
            std::fprintf(stderr, "%s:%d: property violated: %s\n", __FILE__, __LINE__, #cond); \
            std::abort();                                                                 \
        }                                                                                 \
    } while (0)

}  // namespace hdrfilm::fuzz
