// The text of number options, as the tools read them: Tool::number and
// Tool::integer (every numeric option) and hdrfilter's --resolution.  The
// whole text must be the number; anything left over is an error.  (OIIO's
// Strutil::string_to / stoi accept trailing text and return 0 for junk, so
// they cannot tell "12x" or "x" from a number.)
#pragma once

#include <cstdint>
#include <string>

namespace hdrfilm {

/// A finite number in strtod's syntax ("0.5", "-1e3", "0x1p-3").
bool parse_real(const std::string& text, double& v);

/// A whole number in base 10 that fits in int64 ("-12", "+7").
bool parse_whole(const std::string& text, int64_t& v);

/// "WxH": two whole numbers >= 1 that fit in int, digits only ("1920x1080").
bool parse_resolution(const std::string& text, int& w, int& h);

}  // namespace hdrfilm
