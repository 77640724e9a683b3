// Finite results from finite inputs: texkit refuses NaN/Inf on reading
// (--fixnan), so a sum that outgrows a float must end at the largest
// finite value, not at Inf (which later arithmetic turns into NaN).
#pragma once

#include <algorithm>
#include <limits>

namespace texkit {

// v as a float, saturated to +-FLT_MAX (NaN stays NaN).
inline float saturated(double v)
{
    constexpr double big = std::numeric_limits<float>::max();
    return float(std::clamp(v, -big, big));
}

} // namespace texkit
