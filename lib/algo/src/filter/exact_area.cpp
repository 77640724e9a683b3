#include "exact_area.h"

#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/intersections.h>

namespace texkit::tf {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

struct ExactOverlap::Impl {
    std::vector<K::Triangle_2> fan; // the polygon as triangles from corner 0
};

ExactOverlap::ExactOverlap(const Vec2* p, int n) : impl_(new Impl)
{
    K::Point_2 p0(p[0].x, p[0].y);
    for (int k = 1; k + 1 < n; ++k) {
        K::Triangle_2 t(p0, K::Point_2(p[k].x, p[k].y), K::Point_2(p[k + 1].x, p[k + 1].y));
        if (!t.is_degenerate()) // exact predicate: zero-area triangles add nothing
            impl_->fan.push_back(t);
    }
}

ExactOverlap::~ExactOverlap() = default;

namespace {

// |area| of a convex polygon given as points.
double polygon_area(const std::vector<K::Point_2>& pts)
{
    double twice = 0;
    for (std::size_t k = 0; k < pts.size(); ++k) {
        const K::Point_2& a = pts[k];
        const K::Point_2& b = pts[(k + 1) % pts.size()];
        twice += a.x() * b.y() - b.x() * a.y();
    }
    return (twice < 0 ? -twice : twice) * 0.5;
}

} // namespace

double ExactOverlap::texel(long i, long j) const
{
    K::Iso_rectangle_2 square(K::Point_2(double(i), double(j)),
                              K::Point_2(double(i + 1), double(j + 1)));
    double area = 0;
    for (const K::Triangle_2& t : impl_->fan) {
        auto hit = CGAL::intersection(t, square);
        if (!hit)
            continue;
        if (const K::Triangle_2* tri = boost::get<K::Triangle_2>(&*hit)) {
            double a = tri->area();
            area += a < 0 ? -a : a;
        } else if (const auto* pts = boost::get<std::vector<K::Point_2>>(&*hit)) {
            area += polygon_area(*pts);
        } // a point or a segment has no area
    }
    return area;
}

} // namespace texkit::tf
