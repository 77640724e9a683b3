#include "texkit/core/sample.h"

#include <cmath>

#include "texkit/core/error.h"

namespace texkit {

void fetch(const Image& img, int x, int y, Wrap2D wrap, float* out)
{
    int xi = wrap_index(x, img.width, wrap.s);
    int yi = wrap_index(y, img.height, wrap.t);
    if (xi < 0 || yi < 0) {
        for (int c = 0; c < img.channels; ++c)
            out[c] = 0.0f;
        return;
    }
    const float* p = img.at(xi, yi);
    for (int c = 0; c < img.channels; ++c)
        out[c] = p[c];
}

void sample_bilinear(const Image& img, double x, double y, Wrap2D wrap, float* out)
{
    double fx = x - 0.5, fy = y - 0.5;
    double x0 = std::floor(fx), y0 = std::floor(fy);
    float ax = float(fx - x0), ay = float(fy - y0);
    int ix = int(x0), iy = int(y0);
    int xs[2] = { wrap_index(ix, img.width, wrap.s), wrap_index(ix + 1, img.width, wrap.s) };
    int ys[2] = { wrap_index(iy, img.height, wrap.t), wrap_index(iy + 1, img.height, wrap.t) };
    float wx[2] = { 1.0f - ax, ax }, wy[2] = { 1.0f - ay, ay };
    for (int c = 0; c < img.channels; ++c)
        out[c] = 0.0f;
    for (int j = 0; j < 2; ++j) {
        if (ys[j] < 0)
            continue;
        for (int i = 0; i < 2; ++i) {
            if (xs[i] < 0)
                continue;
            float w        = wx[i] * wy[j];
            const float* p = img.at(xs[i], ys[j]);
            for (int c = 0; c < img.channels; ++c)
                out[c] += w * p[c];
        }
    }
}

} // namespace texkit
