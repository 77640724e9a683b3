// Writes a UASTC KTX2 whose blocks are every mode texkit's encoder has, for
// the tests to hand to Basis Universal's own transcoder
// (tests/node/uastc-transcode.mjs):
//   texkit_uastc_blocks OUT.ktx2 [srgb]
// 256x76 texels: block row m (of 19) holds 64 blocks in mode m, each made
// by encode_uastc_block_in_mode from texels that mode can hold (opaque
// colour, colour and alpha, grey and alpha, one colour): gradients, edges
// and noise from a fixed seed. Prints "modes 19 blocks 1216".
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include "texkit/algo/gpu/gpu_format.h"
#include "texkit/algo/gpu/uastc.h"

#include "gpu/gpu_container.h"

using namespace texkit;

int main(int argc, char** argv)
{
    if (argc < 2 || argc > 3 || (argc == 3 && std::string(argv[2]) != "srgb")) {
        std::fprintf(stderr, "usage: texkit_uastc_blocks OUT.ktx2 [srgb]\n");
        return 2;
    }
    const int per_mode = 64, modes = 19;
    std::mt19937 rng(2026);
    std::uniform_int_distribution<int> byte(0, 255);
    std::vector<uint8_t> blocks;
    for (int mode = 0; mode < modes; ++mode)
        for (int k = 0; k < per_mode; ++k) {
            uint8_t px[64];
            const int base = byte(rng), other = byte(rng), step = byte(rng) % 24;
            for (int i = 0; i < 16; ++i)
                for (int c = 0; c < 4; ++c) {
                    int v = 0;
                    switch (k % 4) {
                    case 0: v = byte(rng); break; // noise
                    case 1:
                        v = (base + 7 * c + step * (i % 4 + i / 4)) % 256;
                        break;                                               // gradient
                    case 2: v = (i % 4) + (i / 4) > 2 ? other : base; break; // edge
                    default: v = base + (byte(rng) % 9) - 4; break;          // grain
                    }
                    px[4 * i + c] = uint8_t(std::clamp(v, 0, 255));
                }
            for (int i = 0; i < 16; ++i) {
                if (mode <= 7 || mode == 18)
                    px[4 * i + 3] = 255;
                if (mode >= 15 && mode <= 17)
                    px[4 * i + 1] = px[4 * i + 2] = px[4 * i];
                if (mode == 8)
                    std::memcpy(px + 4 * i, px, 4);
            }
            uint8_t out[16];
            if (!encode_uastc_block_in_mode(px, mode, out) || uastc_block_mode(out) != mode) {
                std::fprintf(stderr, "texkit_uastc_blocks: mode %d refused its block\n", mode);
                return 1;
            }
            blocks.insert(blocks.end(), out, out + 16);
        }
    detail::GpuTexture t;
    t.format                        = &gpu_format(argc == 3 ? "uastc-srgb" : "uastc");
    t.width                         = 4 * per_mode;
    t.height                        = 4 * modes;
    t.alpha                         = true;
    t.keys                          = { { "KTXorientation", "rd" } };
    t.levels                        = { { blocks } };
    const std::vector<uint8_t> file = detail::ktx2_bytes(t);
    FILE* f                         = std::fopen(argv[1], "wb");
    if (!f || std::fwrite(file.data(), 1, file.size(), f) != file.size()
        || std::fclose(f) != 0) {
        std::fprintf(stderr, "texkit_uastc_blocks: %s: cannot write\n", argv[1]);
        return 1;
    }
    std::printf("modes %d blocks %d\n", modes, modes * per_mode);
    return 0;
}
