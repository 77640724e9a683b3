// The area of a convex polygon's overlap with texel squares, by CGAL's
// triangle / iso-rectangle intersection (texfilter's `exact` filter). The
// kernel is Epick: every predicate (which side of a texel edge a corner is
// on, whether the shapes meet) is decided exactly; the crossing points are
// rounded to double, so areas are right to ~1e-16 relative. (Epeck, exact
// constructions too, gives the same areas 25 times slower: 10.5 us against
// 0.42 us per texel here.) Kept in its own file so CGAL's headers are
// compiled once.
#pragma once

#include <memory>

#include "texkit/algo/filter/warp.h"

namespace texkit::tf {

class ExactOverlap {
public:
    // A convex polygon of n >= 3 corners (either orientation).
    ExactOverlap(const Vec2* polygon, int n);
    ~ExactOverlap();
    ExactOverlap(const ExactOverlap&)            = delete;
    ExactOverlap& operator=(const ExactOverlap&) = delete;

    // The area of the polygon inside [i, i+1] x [j, j+1].
    double texel(long i, long j) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace texkit::tf
