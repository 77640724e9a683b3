// A large texture made without holding it: a real HDRI resampled up
// (bilinear) with film grain, written to a tiled EXR in bands of 64 rows,
// so that the 32768^2 inputs of bench/big.sh need a few MB, not 6-13 GB.
//   build/bin/texkit_bench_big SOURCE.exr SIZE OUT.exr [half|float]
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <texkit/core/parallel.h>
#include <texkit/io/io.h>

using namespace texkit;

namespace {

// A hash of the texel's position to (-1, 1): the grain, the same on every run.
float grain(uint64_t x, uint64_t y, int c)
{
    uint64_t h = (x * 0x9E3779B97F4A7C15ull) ^ (y * 0xC2B2AE3D27D4EB4Full) ^ uint64_t(c + 1);
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 29;
    return float(h >> 40) / float(1 << 23) - 1;
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 4) {
        std::fprintf(stderr, "usage: texkit_bench_big SOURCE.exr SIZE OUT.exr [half|float]\n");
        return 2;
    }
    try {
        const int n     = std::atoi(argv[2]);
        const bool half = argc < 5 || std::string(argv[4]) != "float";
        Image src       = read_image(argv[1]);
        const int nc    = 3;
        if (src.channels < nc || n < 1 || n > 65536) {
            std::fprintf(stderr, "texkit_bench_big: an RGB source and a SIZE of 1 to 65536\n");
            return 2;
        }
        Image proto(1, 1, nc);
        proto.channel_names = { "R", "G", "B" };
        proto.alpha_channel = -1;
        proto.colorspace    = "linear";
        proto.source_format = half ? DataFormat::half : DataFormat::float32;
        WriteOptions wo;
        wo.tile_width = wo.tile_height = 64;
        wo.data_format                 = proto.source_format;
        TextureWriter out(argv[3], { { n, n } }, proto, wo);
        const int band = 64;
        std::vector<double> sums(nc, 0.0);
        const double sx = double(src.width) / n, sy = double(src.height) / n;
        for (int y0 = 0; y0 < n; y0 += band) {
            Image b = like(proto, n, std::min(band, n - y0));
            parallel_for(0, b.height, [&](int64_t r0, int64_t r1) {
                for (int64_t r = r0; r < r1; ++r) {
                    const double v = (y0 + r + 0.5) * sy - 0.5;
                    const int j0   = std::clamp(int(std::floor(v)), 0, src.height - 1);
                    const int j1   = std::min(j0 + 1, src.height - 1);
                    const float fy = float(std::clamp(v - j0, 0.0, 1.0));
                    float* row     = b.row(int(r));
                    for (int x = 0; x < n; ++x) {
                        const double u = (x + 0.5) * sx - 0.5;
                        const int i0   = std::clamp(int(std::floor(u)), 0, src.width - 1);
                        const int i1   = (i0 + 1) % src.width; // lat-long: wraps
                        const float fx = float(std::clamp(u - i0, 0.0, 1.0));
                        for (int c = 0; c < nc; ++c) {
                            const float a =
                                src.at(i0, j0)[c] * (1 - fx) + src.at(i1, j0)[c] * fx;
                            const float d =
                                src.at(i0, j1)[c] * (1 - fx) + src.at(i1, j1)[c] * fx;
                            row[x * nc + c] =
                                (a * (1 - fy) + d * fy)
                                * (1 + 0.05f * grain(uint64_t(x), uint64_t(y0 + r), c));
                        }
                    }
                }
            });
            for (std::size_t i = 0; i < b.pixels.size(); ++i)
                sums[i % nc] += b.pixels[i];
            out.write_band(0, y0, b);
        }
        for (double& s : sums)
            s /= double(n) * n;
        out.finish(sums);
    } catch (const Error& e) {
        std::fprintf(stderr, "texkit_bench_big: %s: %s\n", e.file().c_str(), e.what());
        return 1;
    }
    return 0;
}
