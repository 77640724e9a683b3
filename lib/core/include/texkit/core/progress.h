// Progress and notes: long library calls take a Progress and call it from
// the calling thread with the fraction done, 0 to 1; calls that read or
// write files take Notes, one line each on what they found or made. The
// library never prints; the shared CLI draws the bar (never going back) and
// prints notes under --verbose.
#pragma once

#include <algorithm>
#include <functional>
#include <string>

namespace texkit {

using Progress = std::function<void(double fraction_done)>;
using Notes    = std::function<void(const std::string& line)>;

inline void report(const Progress& p, double fraction)
{
    if (p)
        p(fraction);
}

inline void note(const Notes& n, const std::string& line)
{
    if (n)
        n(line);
}

// The span [from, to] of p: a phase's own 0..1 mapped onto the whole run's.
inline Progress part(const Progress& p, double from, double to)
{
    if (!p)
        return {};
    return [p, from, to](double f) { p(from + (to - from) * std::clamp(f, 0.0, 1.0)); };
}

} // namespace texkit
