// Whole container files in memory, from a layout (ktx_container.cpp,
// dds_container.cpp) and the encoded levels.
#include "gpu/gpu_container.h"

#include <algorithm>
#include <cstring>
#include <numeric>

#include "texkit/core/error.h"

#include "bytes.h"

namespace texkit::detail {

namespace {

// The whole file from a layout and the levels held in memory.
std::vector<uint8_t> whole_file(const ContainerLayout& c, const GpuTexture& t)
{
    std::vector<uint8_t> v(std::size_t(c.size), 0);
    std::copy(c.header.begin(), c.header.end(), v.begin());
    for (const auto& [at, bytes] : c.between)
        std::copy(bytes.begin(), bytes.end(), v.begin() + std::ptrdiff_t(at));
    for (std::size_t l = 0; l < t.levels.size(); ++l)
        for (std::size_t i = 0; i < t.levels[l].size(); ++i)
            std::copy(t.levels[l][i].begin(), t.levels[l][i].end(),
                      v.begin() + std::ptrdiff_t(c.offsets[l][i]));
    return v;
}

} // namespace

std::vector<uint8_t> ktx2_bytes(const GpuTexture& t)
{
    return whole_file(ktx2_layout(t, int(t.levels.size())), t);
}

std::vector<uint8_t> dds_bytes(const GpuTexture& t)
{
    return whole_file(dds_layout(t, int(t.levels.size())), t);
}

std::vector<uint8_t> ktx1_bytes(const GpuTexture& t)
{
    return whole_file(ktx1_layout(t, int(t.levels.size())), t);
}

} // namespace texkit::detail
