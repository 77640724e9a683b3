#pragma once
// One pi, one vector template, the quadrature and the half floats for the
// whole library. The environment code works in float (Vec3f: its
// directions come from texel centres and are sampled many times a texel),
// the renderer and the warps in double (Vec3d, Vec2d: ray hits and
// homographies lose too much in float); both are the same template, with
// the same operations in the same order.
#include <cmath>
#include <cstdint>
#include <vector>

namespace texkit {

inline constexpr double pi = 3.14159265358979323846;

// The scalar of `s * v` takes the vector's type (an int or double literal
// multiplies a float vector as a float, as before the template).
template <class T> struct Identity {
    using type = T;
};
template <class T> using Scalar = typename Identity<T>::type;

template <class T> struct Vector2 {
    T x = 0, y = 0;
};
using Vec2d = Vector2<double>;

template <class T> struct Vector3 {
    T x = 0, y = 0, z = 0;
};
using Vec3f = Vector3<float>;
using Vec3d = Vector3<double>;

template <class T> Vector3<T> operator+(Vector3<T> a, Vector3<T> b)
{
    return { a.x + b.x, a.y + b.y, a.z + b.z };
}
template <class T> Vector3<T> operator-(Vector3<T> a, Vector3<T> b)
{
    return { a.x - b.x, a.y - b.y, a.z - b.z };
}
template <class T> Vector3<T> operator-(Vector3<T> a)
{
    return { -a.x, -a.y, -a.z };
}
template <class T> Vector3<T> operator*(Scalar<T> s, Vector3<T> a)
{
    return { s * a.x, s * a.y, s * a.z };
}
template <class T> T dot(Vector3<T> a, Vector3<T> b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T> Vector3<T> cross(Vector3<T> a, Vector3<T> b)
{
    return { a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x };
}
template <class T> T length(Vector3<T> a)
{
    return std::sqrt(dot(a, a));
}
// The unit vector along a; +Z for the zero vector (a direction is needed
// even where a degenerate texel or surface gives none).
template <class T> Vector3<T> normalize(Vector3<T> a)
{
    T l = length(a);
    return l > 0 ? (T(1) / l) * a : Vector3<T> { 0, 0, 1 };
}
// The mirror direction of d (towards the surface) about the unit normal n.
template <class T> Vector3<T> reflect(Vector3<T> d, Vector3<T> n)
{
    return d - T(2) * dot(d, n) * n;
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n), exact for
// polynomials of degree < 2n.
struct Quadrature {
    std::vector<double> x, w;
};
Quadrature gauss_legendre(int n);

// IEEE half from float and back, rounding to nearest even (beyond 65504:
// the largest finite half; NaN stays a quiet NaN).
uint16_t float_to_half(float v);
float half_to_float(uint16_t h);

} // namespace texkit
