// Number options' text (options.h).
#include "hdrfilm/options.h"

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>

namespace hdrfilm {

bool parse_real(const std::string& text, double& v)
{
    if (text.empty())
        return false;
    char* end = nullptr;
    errno = 0;
    const double d = std::strtod(text.c_str(), &end);
    // strtod stops at a NUL: "1\0x" must not pass for "1".
    if (end != text.c_str() + text.size() || !std::isfinite(d))
        return false;
    v = d;
    return true;
}

bool parse_whole(const std::string& text, int64_t& v)
{
    if (text.empty())
        return false;
    char* end = nullptr;
    errno = 0;
    const long long n = std::strtoll(text.c_str(), &end, 10);
    if (end != text.c_str() + text.size() || errno == ERANGE)
        return false;
    v = n;
    return true;
}

bool parse_resolution(const std::string& text, int& w, int& h)
{
    // Digits only, so no sign, space or "0x" prefix slips through strtoll.
    const size_t x = text.find('x');
    if (x == std::string::npos || x == 0 || x + 1 == text.size())
        return false;
    for (size_t i = 0; i < text.size(); ++i)
        if (i != x && (text[i] < '0' || text[i] > '9'))
            return false;
    int64_t a = 0, b = 0;
    if (!parse_whole(text.substr(0, x), a) || !parse_whole(text.substr(x + 1), b))
        return false;
    if (a < 1 || b < 1 || a > INT_MAX || b > INT_MAX)
        return false;
    w = int(a), h = int(b);
    return true;
}

}  // namespace hdrfilm
