#include "texkit/algo/ibl/rgbd.h"

#include <algorithm>
#include <cmath>

namespace texkit {

namespace {

float quantised(double v) // to the nearest of 0, 1/255, ..., 1
{
    return float(std::round(std::clamp(v, 0.0, 1.0) * 255) / 255);
}

} // namespace

Image rgbd_encode(const Image& linear)
{
    Image out(linear.width, linear.height, 4);
    out.colorspace    = "data";
    out.channel_names = { "R", "G", "B", "A" };
    out.alpha_channel = 3;
    const int nc      = linear.channels;
    for (int y = 0; y < linear.height; ++y)
        for (int x = 0; x < linear.width; ++x) {
            const float* p = linear.at(x, y);
            double c[3];
            for (int i = 0; i < 3; ++i)
                c[i] = std::max(0.0, double(p[nc >= 3 ? i : 0]));
            const double m = std::max({ c[0], c[1], c[2], 1e-7 });
            const double d = std::min(1.0, std::floor(std::max(255 / m, 1.0)) / 255);
            float* o       = out.at(x, y);
            for (int i = 0; i < 3; ++i)
                o[i] = quantised(std::pow(c[i] * d, 1 / 2.2));
            o[3] = float(d); // a whole number over 255 already
        }
    return out;
}

Image rgbd_decode(const Image& rgbd)
{
    Image out(rgbd.width, rgbd.height, 3);
    for (int y = 0; y < rgbd.height; ++y)
        for (int x = 0; x < rgbd.width; ++x) {
            const float* p = rgbd.at(x, y);
            float* o       = out.at(x, y);
            for (int i = 0; i < 3; ++i)
                o[i] = p[3] > 0 ? float(std::pow(double(p[i]), 2.2) / p[3]) : 0.0f;
        }
    return out;
}

} // namespace texkit
