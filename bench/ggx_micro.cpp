// The GGX tree's search alone: nodes and texels looked at, time per output
// direction at a few roughnesses on a lat-long EXR, and the error against
// the texel-by-texel integral (ExactIrradiance::ggx) on some of them.
//   build/bin/texkit_bench_ggx INPUT.exr [TOLERANCE [CHECKS]]
// (CHECKS directions compared, 84 unless given; 0 for profiling the search.)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <texkit/algo/env/envmap.h>
#include <texkit/algo/ibl/irradiance.h>
#include <texkit/io/io.h>

using namespace texkit;
using namespace texkit::env;

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: texkit_bench_ggx INPUT.exr [TOLERANCE [CHECKS]]\n");
        return 2;
    }
    const double tolerance = argc > 2 ? std::atof(argv[2]) : 0.01;
    const int checks       = argc > 3 ? std::atoi(argv[3]) : 84;
    std::vector<Image> images;
    images.push_back(read_image(argv[1]));
    Environment env(std::move(images), Layout::latlong, Convention::openexr,
                    Projection::equirect, argv[1]);
    auto t0 = std::chrono::steady_clock::now();
    LobeTree tree(env);
    std::printf("tree: %.3f s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ExactIrradiance exact(env);
    // Directions on a 128^2 face of the cube's +X, every other row: a
    // block of neighbours, as the maps query them.
    for (double roughness : { 0.106, 0.134, 0.225, 0.293 }) {
        const double alpha = roughness * roughness;
        std::vector<Vec3> dirs;
        const int s = 128;
        for (int y = 0; y < s; y += 2)
            for (int x = 0; x < s; ++x) {
                const double a = 2 * (x + 0.5) / s - 1, b = 2 * (y + 0.5) / s - 1;
                const double l = std::sqrt(1 + a * a + b * b);
                dirs.push_back({ float(1 / l), float(-b / l), float(-a / l) });
            }
        std::vector<double> got(3 * dirs.size());
        double visits = 0, texels = 0;
        auto t = std::chrono::steady_clock::now();
        for (std::size_t i = 0; i < dirs.size(); ++i) {
            tree.ggx(dirs[i], alpha, tolerance, &got[3 * i]);
            visits += double(LobeTree::last_visits()),
                texels += double(LobeTree::last_texels());
        }
        const double sec =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
        double mean = 0, worst = 0, want[3];
        int checked = 0;
        for (std::size_t i = 0; checked < checks && i < dirs.size(); i += 97, ++checked) {
            exact.ggx(dirs[i], alpha, want);
            for (int c = 0; c < 3; ++c) {
                const double e = std::abs(got[3 * i + c] - want[c]) / std::abs(want[c]);
                mean += e / 3, worst = std::max(worst, e);
            }
        }
        const double n = double(dirs.size());
        std::printf("roughness %.3f: %.0f visits (%.0f texels), %.2f us per output, error mean "
                    "%.4f%% max %.4f%%\n",
                    roughness, visits / n, texels / n, 1e6 * sec / n,
                    100 * mean / std::max(checked, 1), 100 * worst);
    }
}
