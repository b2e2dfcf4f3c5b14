// The memory a tool may use (--max-memory, tool.h): one limit for the
// process, which the algorithms that need working memory beyond their
// frames (hdrbloom's methods, the local tone-mapping operators, hdrfilter's
// film) check before they allocate, so that a frame too large for this
// machine is refused in one line instead of ending under the OOM killer.
#pragma once

#include <cstdint>
#include <string>

namespace hdrfilm {

/// The default limit: this fraction of the machine's physical memory.
inline constexpr double kDefaultMemoryFraction = 0.5;

/// kDefaultMemoryFraction of physical memory (OIIO::Sysutil), or 8 GiB
/// when that is unknown.
int64_t default_memory_limit();

/// The process's limit in bytes (default_memory_limit() until set).
int64_t memory_limit();
void set_memory_limit(int64_t bytes);

/// "1.5 GiB", "640 MiB", "12 KiB", "100 B".
std::string format_bytes(double bytes);

/// A size as --max-memory takes it: bytes, or a number with K, M, G or T
/// (powers of 1024, an optional "iB" or "B" after).  False if it is not.
bool parse_bytes(const std::string& text, int64_t& bytes);

/// Whether a frame's work needing `bytes` in all (its frames included) fits
/// the limit; if not, false with `err` = "needs 7.2 GiB for <what>, more
/// than --max-memory 4 GiB".
bool memory_allows(double bytes, const std::string& what, std::string& err);

}  // namespace hdrfilm
