// KTX2 headers: the level index, the data format descriptor, key/values,
// and a Zstandard-supercompressed level 0 unpacked.
#include <cstring>

#include <zstd.h>

#include "gpu/gpu_layout.h"

namespace texkit::detail::gpu_file {

Layout parse_ktx2(const std::vector<unsigned char>& b, const std::string& path,
                  const Limits& limits, std::string& colorspace,
                  std::map<std::string, std::string>& attributes)
{
    if (b.size() < 80)
        throw Error(path, "its KTX2 header is cut short (" + std::to_string(b.size())
                              + " bytes): the file is damaged");
    Layout l;
    const uint32_t vk    = u32_at(b, 12);
    l.width              = int(std::min<uint32_t>(u32_at(b, 20), 1u << 30));
    l.height             = int(std::min<uint32_t>(u32_at(b, 24), 1u << 30));
    const uint32_t depth = u32_at(b, 28), layers = u32_at(b, 32), faces = u32_at(b, 36);
    const uint32_t levels = u32_at(b, 40), scheme = u32_at(b, 44);
    l.levels         = int(std::min<uint32_t>(std::max<uint32_t>(levels, 1), 1u << 30));
    l.claimed_levels = levels;
    if (depth > 0)
        throw Error(path, "is a KTX2 volume texture; texkit reads 2D textures and cube maps");
    if (layers > 1)
        throw Error(path, "is a KTX2 array of " + std::to_string(layers)
                              + " layers; texkit reads single textures");
    if (faces != 1 && faces != 6)
        throw Error(path, "its KTX2 header claims " + std::to_string(faces)
                              + " faces (1 or 6 are possible): the file is damaged");
    l.faces = int(faces);
    if (scheme != 0 && scheme != 2)
        throw Error(path, "is a supercompressed KTX2 (scheme " + std::to_string(scheme)
                              + "); texkit reads uncompressed and Zstandard (2) KTX2 levels");
    // The data format descriptor's colour model and transfer, when it has them.
    const uint64_t dfd_at = u32_at(b, 48), dfd_len = u32_at(b, 52);
    const bool has_dfd = dfd_len >= 16 && dfd_at <= b.size() && dfd_len <= b.size() - dfd_at;
    const uint32_t model_word = has_dfd ? u32_at(b, std::size_t(dfd_at) + 12) : 0;
    const uint32_t model = model_word & 0xFF, transfer = (model_word >> 16) & 0xFF;
    const GpuFormat* f = nullptr;
    if (vk == 0 && model == 166) // KHR_DF_MODEL_UASTC
        f = &gpu_format(transfer == 2 ? "uastc-srgb" : "uastc");
    else if (vk == 0)
        throw Error(path, "is a KTX2 of VK_FORMAT_UNDEFINED in Basis Universal's ETC1S or "
                          "another model than UASTC; texkit does not read it");
    else
        f = by_vk(vk);
    if (!f)
        throw Error(path, "is a KTX2 of VkFormat " + std::to_string(vk)
                              + ", which texkit does not read (it reads the formats it "
                                "writes: see --gpu-format in mkmip(1))");
    use_table(l, *f);
    l.what = "KTX2 " + f->name;
    check_size(path, l, limits, "KTX2");
    const uint64_t index_end = 80 + 24 * uint64_t(l.levels);
    if (index_end > b.size())
        throw Error(path, "its KTX2 level index is cut short: the file is damaged");
    const uint64_t lv0_at = u64_at(b, 80), lv0_len = u64_at(b, 88), lv0_raw = u64_at(b, 96);
    const uint64_t expect = level_bytes(l, 0) * uint64_t(l.faces);
    if (scheme == 2) { // Zstandard: level 0 decompressed to exactly its size
        if (lv0_raw != expect)
            throw Error(path, "its KTX2 level 0 claims " + std::to_string(lv0_raw)
                                  + " bytes uncompressed where " + std::to_string(l.width) + "x"
                                  + std::to_string(l.height) + " " + f->name + " needs "
                                  + std::to_string(expect) + ": the file is damaged");
        if (lv0_at > b.size() || lv0_len > b.size() - lv0_at)
            throw Error(path, "is cut short: its KTX2 level 0 lies past the file's "
                                  + std::to_string(b.size()) + " bytes");
        l.unpacked.resize(std::size_t(expect));
        const std::size_t got = ZSTD_decompress(l.unpacked.data(), l.unpacked.size(),
                                                b.data() + lv0_at, std::size_t(lv0_len));
        if (ZSTD_isError(got) || got != expect)
            throw Error(path,
                        std::string("its KTX2 level 0 does not decompress (Zstandard: ")
                            + (ZSTD_isError(got) ? ZSTD_getErrorName(got) : "a wrong size")
                            + "): the file is damaged");
        for (int face = 0; face < l.faces; ++face)
            l.level0.push_back(uint64_t(face) * level_bytes(l, 0));
    } else if (lv0_len != expect || lv0_raw != expect)
        throw Error(path, "its KTX2 level 0 holds " + std::to_string(lv0_len) + " bytes where "
                              + std::to_string(l.width) + "x" + std::to_string(l.height) + " "
                              + f->name + " needs " + std::to_string(expect)
                              + ": the file is damaged");
    if (scheme == 0) {
        if (lv0_at > b.size() || lv0_len > b.size() - lv0_at)
            throw Error(path, "is cut short: its KTX2 level 0 lies past the file's "
                                  + std::to_string(b.size()) + " bytes");
        for (int face = 0; face < l.faces; ++face)
            l.level0.push_back(lv0_at + uint64_t(face) * level_bytes(l, 0));
    }
    // The colour transfer from the data format descriptor, when there is one.
    colorspace = f->srgb || transfer == 2 ? "sRGB" : "linear";
    // texkit's own keys (texkit:convention, texkit:roughness ...).
    const uint64_t kvd_at = u32_at(b, 56), kvd_len = u32_at(b, 60);
    if (kvd_at <= b.size() && kvd_len <= b.size() - kvd_at) {
        uint64_t p = kvd_at, end = kvd_at + kvd_len;
        while (p + 4 <= end) {
            const uint64_t n = u32_at(b, std::size_t(p));
            if (n > end - p - 4)
                break;
            const char* kv            = reinterpret_cast<const char*>(b.data() + p + 4);
            const std::size_t key_len = strnlen(kv, std::size_t(n));
            if (key_len < n) {
                std::string key(kv, key_len);
                std::string value(kv + key_len + 1, std::size_t(n - key_len - 1));
                while (!value.empty() && value.back() == '\0')
                    value.pop_back();
                if (key.rfind("texkit:", 0) == 0)
                    attributes[key] = value;
            }
            p += 4 + (n + 3) / 4 * 4;
        }
    }
    return l;
}

} // namespace texkit::detail::gpu_file
