// What texkit's BC7 and BC6H encoders share: a line through a block's
// texels (principal axis, least-squares refit of its ends to the chosen
// indices, the nearest palette entries) and the blocks' bit packing, least
// significant bit first.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace texkit::bc {

// The line through the listed texels (all 16 when `texels` is null), C
// channels each, `stride` floats apart: their mean, the principal axis
// (power iteration on the covariance, starting from `axis`) and, as its
// ends, the texels' extreme projections on it.
template <int C>
void fit_line(const float* px, int stride, const int* texels, int count, float (&axis)[C],
              int iterations, float (&ends)[2][C])
{
    auto texel    = [&](int j) { return px + stride * (texels ? texels[j] : j); };
    float mean[C] = {}, cov[C][C] = {};
    for (int j = 0; j < count; ++j)
        for (int c = 0; c < C; ++c)
            mean[c] += texel(j)[c] / float(count);
    for (int j = 0; j < count; ++j)
        for (int a = 0; a < C; ++a)
            for (int b = 0; b < C; ++b)
                cov[a][b] += (texel(j)[a] - mean[a]) * (texel(j)[b] - mean[b]);
    for (int it = 0; it < iterations; ++it) {
        float n[C] = {}, m = 0;
        for (int a = 0; a < C; ++a) {
            for (int b = 0; b < C; ++b)
                n[a] += cov[a][b] * axis[b];
            m = std::max(m, std::abs(n[a]));
        }
        if (m <= 0)
            break;
        for (int c = 0; c < C; ++c)
            axis[c] = n[c] / m;
    }
    float l2 = 0;
    for (float a : axis)
        l2 += a * a;
    float tmin = 0, tmax = 0;
    if (l2 > 0)
        for (int j = 0; j < count; ++j) {
            float t = 0;
            for (int c = 0; c < C; ++c)
                t += (texel(j)[c] - mean[c]) * axis[c];
            tmin = std::min(tmin, t / l2), tmax = std::max(tmax, t / l2);
        }
    for (int c = 0; c < C; ++c) {
        ends[0][c] = mean[c] + tmin * axis[c];
        ends[1][c] = mean[c] + tmax * axis[c];
    }
}

// Least squares for a line's two ends given each listed texel's palette
// index (its weight of the second end: weights64[index] / 64); false when
// the weights cannot tell the ends apart.
template <int C>
bool refit_ends(const float* px, int stride, const int* texels, int count, const int* weights64,
                const uint8_t* idx, float (&ends)[2][C])
{
    float aa = 0, ab = 0, bb = 0, av[C] = {}, bv[C] = {};
    for (int j = 0; j < count; ++j) {
        const int i    = texels ? texels[j] : j;
        const float* p = px + stride * i;
        float b = weights64[idx[i]] / 64.0f, a = 1 - b;
        aa += a * a, ab += a * b, bb += b * b;
        for (int c = 0; c < C; ++c)
            av[c] += a * p[c], bv[c] += b * p[c];
    }
    const float det = aa * bb - ab * ab;
    if (std::abs(det) < 1e-6f)
        return false;
    for (int c = 0; c < C; ++c) {
        ends[0][c] = (bb * av[c] - ab * bv[c]) / det;
        ends[1][c] = (aa * bv[c] - ab * av[c]) / det;
    }
    return true;
}

// For each listed texel, the nearest of a palette of N colours along one
// line (pal[0] and pal[N-1] its ends, nearly evenly spaced between: the
// nearest is one of the two steps around the texel's projection). Fills
// the texels' indices; returns their squared error.
template <int C, int N>
float nearest_on_line(const float (&pal)[N][C], const float* px, int stride, const int* texels,
                      int count, uint8_t* idx)
{
    float d[C], dd = 0;
    for (int c = 0; c < C; ++c) {
        d[c] = pal[N - 1][c] - pal[0][c];
        dd += d[c] * d[c];
    }
    const float scale = dd > 0 ? float(N - 1) / dd : 0.0f;
    float total       = 0;
    for (int j = 0; j < count; ++j) {
        const int i    = texels ? texels[j] : j;
        const float* p = px + stride * i;
        float t        = 0;
        for (int c = 0; c < C; ++c)
            t += (p[c] - pal[0][c]) * d[c];
        const int k0 = std::clamp(int(t * scale), 0, N - 2);
        float e0 = 0, e1 = 0;
        for (int c = 0; c < C; ++c) {
            float a = p[c] - pal[k0][c], b = p[c] - pal[k0 + 1][c];
            e0 += a * a, e1 += b * b;
        }
        idx[i] = uint8_t(k0 + (e1 < e0));
        total += std::min(e0, e1);
    }
    return total;
}

inline void put_bits(uint8_t* out, int& at, uint32_t value, int bits)
{
    for (int b = 0; b < bits; ++b, ++at)
        if (value >> b & 1)
            out[at >> 3] |= uint8_t(1 << (at & 7));
}

inline uint32_t get_bits(const uint8_t* in, int& at, int bits)
{
    uint32_t v = 0;
    for (int b = 0; b < bits; ++b, ++at)
        v |= uint32_t(in[at >> 3] >> (at & 7) & 1) << b;
    return v;
}

// An estimate of a partition's error: what is left off each subset's
// principal line (the covariance's trace less its largest eigenvalue).
inline float partition_estimate(const float* px, int stride, uint16_t mask)
{
    float total = 0;
    for (int sub = 0; sub < 2; ++sub) {
        float sum[3] = {}, sq[6] = {};
        int n = 0;
        for (int i = 0; i < 16; ++i) {
            if (((mask >> i) & 1) != sub)
                continue;
            const float* c = px + stride * i;
            ++n;
            for (int k = 0; k < 3; ++k)
                sum[k] += c[k];
            sq[0] += c[0] * c[0], sq[1] += c[0] * c[1], sq[2] += c[0] * c[2];
            sq[3] += c[1] * c[1], sq[4] += c[1] * c[2], sq[5] += c[2] * c[2];
        }
        if (n < 2)
            continue;
        const float inv = 1.0f / float(n);
        float cov[6]    = { sq[0] - sum[0] * sum[0] * inv, sq[1] - sum[0] * sum[1] * inv,
                            sq[2] - sum[0] * sum[2] * inv, sq[3] - sum[1] * sum[1] * inv,
                            sq[4] - sum[1] * sum[2] * inv, sq[5] - sum[2] * sum[2] * inv };
        float v[3] = { 1, 1, 1 }, lambda = 0;
        for (int it = 0; it < 4; ++it) {
            float w[3] = { cov[0] * v[0] + cov[1] * v[1] + cov[2] * v[2],
                           cov[1] * v[0] + cov[3] * v[1] + cov[4] * v[2],
                           cov[2] * v[0] + cov[4] * v[1] + cov[5] * v[2] };
            float l    = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            if (l <= 0)
                break;
            lambda = l / std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            for (int k = 0; k < 3; ++k)
                v[k] = w[k] / l;
        }
        total += cov[0] + cov[3] + cov[5] - lambda;
    }
    return total;
}

} // namespace texkit::bc
