// Four floats (or two doubles) side by side (GCC's vector extension: SSE on x86-64, plain
// lanes elsewhere). Each operation is IEEE single precision lane by lane,
// so results are the same bytes with or without the SSE backend.
#pragma once

#include <cmath>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace texkit::simd {

typedef float f4 __attribute__((vector_size(16)));
typedef double d2 __attribute__((vector_size(16)));

inline f4 load4(const float* p)
{
    f4 v;
    __builtin_memcpy(&v, p, 16);
    return v;
}

inline f4 sqrt4(f4 x)
{
#if defined(__SSE__)
    return f4(_mm_sqrt_ps(__m128(x)));
#else
    return f4 { std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3]) };
#endif
}

// max(x, 0); a NaN lane gives 0 in both backends.
inline f4 max0(f4 x)
{
#if defined(__SSE__)
    return f4(_mm_max_ps(__m128(x), _mm_setzero_ps()));
#else
    f4 r;
    for (int i = 0; i < 4; ++i)
        r[i] = x[i] > 0 ? x[i] : 0.0f;
    return r;
#endif
}

// The four lanes' sum in double, in a fixed order.
inline double total(f4 x)
{
    return (double(x[0]) + double(x[1])) + (double(x[2]) + double(x[3]));
}

} // namespace texkit::simd
