// Writes a UASTC KTX2 whose blocks are every mode texkit's encoder has, for
// the tests to hand to Basis Universal's own transcoder
// (tests/node/uastc-transcode.mjs):
//   texkit_uastc_blocks OUT.ktx2 [srgb] [bc7=MODEL.ktx2]
// 256x76 texels: block row m (of 19) holds 64 blocks in mode m, each made
// by encode_uastc_block_in_mode from texels that mode can hold (opaque
// colour, colour and alpha, grey and alpha, one colour): gradients, edges
// and noise from a fixed seed. Prints "modes 19 blocks 1216". With bc7=,
// MODEL.ktx2 (rgba8) holds the texels texkit expects of the blocks'
// transcode to BC7 (decode_uastc_block_as_bc7).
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
    bool srgb = false;
    std::string model;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "srgb")
            srgb = true;
        else if (a.rfind("bc7=", 0) == 0 && a.size() > 4)
            model = a.substr(4);
        else
            argc = 0;
    }
    if (argc < 2) {
        std::fprintf(stderr, "usage: texkit_uastc_blocks OUT.ktx2 [srgb] [bc7=MODEL.ktx2]\n");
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
    auto write = [](const std::string& name, const detail::GpuTexture& t) {
        const std::vector<uint8_t> file = detail::ktx2_bytes(t);
        FILE* f                         = std::fopen(name.c_str(), "wb");
        if (!f || std::fwrite(file.data(), 1, file.size(), f) != file.size()
            || std::fclose(f) != 0) {
            std::fprintf(stderr, "texkit_uastc_blocks: %s: cannot write\n", name.c_str());
            return false;
        }
        return true;
    };
    detail::GpuTexture t;
    t.format = &gpu_format(srgb ? "uastc-srgb" : "uastc");
    t.width  = 4 * per_mode;
    t.height = 4 * modes;
    t.alpha  = true;
    t.keys   = { { "KTXorientation", "rd" } };
    t.levels = { { blocks } };
    if (!write(argv[1], t))
        return 1;
    if (!model.empty()) { // the blocks' BC7 transcode as texkit models it
        std::vector<uint8_t> texels(std::size_t(t.width) * t.height * 4);
        for (std::size_t k = 0; k < blocks.size() / 16; ++k) {
            uint8_t rgba[64];
            decode_uastc_block_as_bc7(&blocks[16 * k], rgba);
            const std::size_t bx = k % per_mode, by = k / per_mode;
            for (int i = 0; i < 16; ++i)
                std::memcpy(&texels[((4 * by + i / 4) * t.width + 4 * bx + i % 4) * 4],
                            rgba + 4 * i, 4);
        }
        detail::GpuTexture m = t;
        m.format             = &gpu_format(srgb ? "rgba8-srgb" : "rgba8");
        m.levels             = { { texels } };
        if (!write(model, m))
            return 1;
    }
    std::printf("modes %d blocks %d\n", modes, modes * per_mode);
    return 0;
}
