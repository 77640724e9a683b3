// Gauss-Legendre quadrature and half floats; see texkit/core/math.h.
#include "texkit/core/math.h"

#include <cmath>
#include <cstring>

namespace texkit {

Quadrature gauss_legendre(int n)
{
    Quadrature q;
    for (int i = 0; i < n; ++i) {
        double z = std::cos(pi * (i + 0.75) / (n + 0.5)), pp = 0;
        for (int it = 0; it < 100; ++it) {
            double p1 = 1, p2 = 0;
            for (int j = 1; j <= n; ++j) {
                double p3 = p2;
                p2        = p1;
                p1        = ((2 * j - 1) * z * p2 - (j - 1) * p3) / j;
            }
            pp        = n * (z * p1 - p2) / (z * z - 1);
            double dz = p1 / pp;
            z -= dz;
            if (std::fabs(dz) < 1e-15)
                break;
        }
        q.x.push_back(z);
        q.w.push_back(2 / ((1 - z * z) * pp * pp));
    }
    return q;
}

uint16_t float_to_half(float v)
{
    uint32_t x;
    std::memcpy(&x, &v, 4);
    uint32_t sign = (x >> 16) & 0x8000u;
    uint32_t abs  = x & 0x7fffffffu;
    if (abs >= 0x7f800000u) // Inf or NaN
        return uint16_t(sign | 0x7c00u | (abs > 0x7f800000u ? 0x200u : 0u));
    if (abs >= 0x477ff000u) // rounds to beyond 65504: the largest finite half
        return uint16_t(sign | 0x7bffu);
    if (abs < 0x38800000u) { // subnormal half (or zero): units of 2^-24
        float a;
        std::memcpy(&a, &abs, 4);
        return uint16_t(sign | uint32_t(std::nearbyint(std::ldexp(a, 24))));
    }
    // Normal: drop 13 mantissa bits, rounding to nearest even.
    uint32_t h    = ((abs - 0x38000000u) >> 13);
    uint32_t rest = abs & 0x1fffu;
    if (rest > 0x1000u || (rest == 0x1000u && (h & 1u)))
        ++h;
    return uint16_t(sign | h);
}

float half_to_float(uint16_t h)
{
    uint32_t sign = uint32_t(h & 0x8000u) << 16;
    uint32_t e = (h >> 10) & 31u, m = h & 1023u;
    float v;
    if (e == 0)
        v = std::ldexp(float(m), -24);
    else if (e == 31)
        v = m ? NAN : INFINITY;
    else
        v = std::ldexp(float(m | 1024u), int(e) - 25);
    uint32_t x;
    std::memcpy(&x, &v, 4);
    x |= sign;
    std::memcpy(&v, &x, 4);
    return v;
}

} // namespace texkit
