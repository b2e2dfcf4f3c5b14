// --max-memory (memory.h).
#include "hdrfilm/memory.h"

#include <OpenImageIO/strutil.h>
#include <OpenImageIO/sysutil.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdlib>

namespace hdrfilm {

namespace {
std::atomic<int64_t> g_limit{0};  // 0: not set, the default applies
}

int64_t default_memory_limit()
{
    const double phys = double(OIIO::Sysutil::physical_memory());
    return phys > 0 ? int64_t(kDefaultMemoryFraction * phys) : int64_t(8) << 30;
}

int64_t memory_limit()
{
    const int64_t v = g_limit.load();
    return v > 0 ? v : default_memory_limit();
}

void set_memory_limit(int64_t bytes) { g_limit = bytes; }

std::string format_bytes(double bytes)
{
    static const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
    int u = 0;
    while (u < 4 && bytes >= 1024) {
        bytes /= 1024;
        ++u;
    }
    return u == 0 ? OIIO::Strutil::fmt::format("{:.0f} B", bytes)
                  : OIIO::Strutil::fmt::format("{:.3g} {}", bytes, units[u]);
}

bool parse_bytes(const std::string& text, int64_t& bytes)
{
    const char* s = text.c_str();
    char* end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s || !std::isfinite(v) || v <= 0)
        return false;
    std::string unit = OIIO::Strutil::lower(end);
    double scale = 1;
    if (!unit.empty()) {
        const char u = unit[0];
        const std::string rest = unit.substr(1);
        if (u == 'b' && rest.empty())
            scale = 1;
        else if ((u == 'k' || u == 'm' || u == 'g' || u == 't')
                 && (rest.empty() || rest == "b" || rest == "ib"))
            scale = std::ldexp(1.0, 10 * (u == 'k' ? 1 : u == 'm' ? 2 : u == 'g' ? 3 : 4));
        else
            return false;
    }
    const double b = v * scale;
    if (b < 1 || b > 9.0e18)
        return false;
    bytes = int64_t(b);
    return true;
}

bool memory_allows(double bytes, const std::string& what, std::string& err)
{
    const int64_t limit = memory_limit();
    if (bytes <= double(limit))
        return true;
    err = OIIO::Strutil::fmt::format("needs {} for {}, more than --max-memory {}",
                                     format_bytes(bytes), what, format_bytes(double(limit)));
    return false;
}

}  // namespace hdrfilm
