// Constants and small numerical helpers shared by the library.
#pragma once

namespace hdrfilm {

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace hdrfilm
