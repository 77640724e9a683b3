// In-memory summed-area table build against a memcpy of the same bytes:
// the table should run at memory bandwidth. Prints ns per pixel-channel,
// the median of several runs, Google-Benchmark style.
//   build/bin/texkit_bench_sat [SIZE]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <texkit/algo/mip/sat.h>
#include <texkit/core/parallel.h>

namespace {

template <class F> double median_seconds(F f, int runs = 7)
{
    std::vector<double> t;
    for (int i = 0; i < runs; ++i) {
        auto a = std::chrono::steady_clock::now();
        f();
        t.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

} // namespace

int main(int argc, char** argv)
{
    int size = argc > 1 ? std::atoi(argv[1]) : 4096;
    texkit::Image img(size, size, 3);
    uint32_t s = 1;
    for (float& v : img.pixels) {
        s = s * 1664525u + 1013904223u;
        v = float(s >> 8) / float(1 << 24);
    }
    img.source_format = texkit::DataFormat::float32;
    const double n    = double(img.value_count());
    std::vector<float> dst(img.pixels.size());
    double tcopy = median_seconds(
        [&] { std::memcpy(dst.data(), img.pixels.data(), img.pixels.size() * sizeof(float)); });
    texkit::SatOptions o;
    double tsat = median_seconds([&] { texkit::build_sat(img, o); });
    texkit::SatOptions u;
    u.type              = texkit::SatType::uint32;
    texkit::Image codes = img;
    codes.source_format = texkit::DataFormat::uint8;
    double tu           = median_seconds([&] { texkit::build_sat(codes, u); });
    std::printf("%dx%dx3, %d threads\n", size, size, texkit::threads());
    std::printf("%-32s %8.3f ns/pixel-channel\n", "memcpy of the same bytes", 1e9 * tcopy / n);
    std::printf("%-32s %8.3f ns/pixel-channel (%.1fx memcpy)\n", "build_sat float, mean offset",
                1e9 * tsat / n, tsat / tcopy);
    std::printf("%-32s %8.3f ns/pixel-channel (%.1fx memcpy)\n", "build_sat uint32",
                1e9 * tu / n, tu / tcopy);
}
