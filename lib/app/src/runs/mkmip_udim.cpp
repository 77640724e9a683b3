// mkmip's UDIM sets: a pattern's tiles found on disk and made one by one.
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include <dirent.h>

#include "texkit/app/mkmip.h"
#include "texkit/core/error.h"

namespace texkit {

namespace {

// The UDIM tokens tools use: Mari's and most DCCs' <UDIM>, Houdini's
// %(UDIM)d, RenderMan's _MAPID_; each stands for a tile's 4-digit number,
// 1001 + u + 10 v.
const char* const udim_tokens[] = { "<UDIM>", "<udim>", "%(UDIM)d", "_MAPID_" };

// Where the token is in `name`, and its length (0 when none).
std::pair<std::size_t, std::size_t> find_udim_token(const std::string& name)
{
    for (const char* t : udim_tokens)
        if (auto at = name.find(t); at != std::string::npos)
            return { at, std::strlen(t) };
    return { std::string::npos, 0 };
}

std::string udim_file(const std::string& pattern, int udim)
{
    const auto [at, len] = find_udim_token(pattern);
    return pattern.substr(0, at) + std::to_string(udim) + pattern.substr(at + len);
}

// Every tile of the set on disk, by number.
std::vector<int> udim_tiles(const std::string& pattern)
{
    const auto slash      = pattern.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : pattern.substr(0, slash + 1);
    const auto [at, len]  = find_udim_token(pattern);
    if (slash != std::string::npos && at < slash)
        throw usage_error("the UDIM token in '" + printable(pattern)
                          + "' must be in the file's name, not its folder");
    const std::size_t base   = slash == std::string::npos ? 0 : slash + 1;
    const std::string prefix = pattern.substr(base, at - base),
                      suffix = pattern.substr(at + len);
    std::vector<int> tiles;
    DIR* d = ::opendir(dir.c_str());
    if (!d)
        throw Error(dir, std::string("cannot list the UDIM tiles: ") + std::strerror(errno));
    while (const dirent* e = ::readdir(d)) {
        const std::string n = e->d_name;
        if (n.size() != prefix.size() + 4 + suffix.size() || n.compare(0, prefix.size(), prefix)
            || n.compare(n.size() - suffix.size(), suffix.size(), suffix))
            continue;
        const std::string digits = n.substr(prefix.size(), 4);
        if (std::all_of(digits.begin(), digits.end(),
                        [](char c) { return c >= '0' && c <= '9'; })
            && std::stoi(digits) >= 1001)
            tiles.push_back(std::stoi(digits));
    }
    ::closedir(d);
    std::sort(tiles.begin(), tiles.end());
    return tiles;
}

} // namespace

bool is_udim_pattern(const std::string& name)
{
    return find_udim_token(name).second > 0;
}

void make_mip_texture_set(const std::string& input, const std::string& output,
                          const MipTextureOptions& opts)
{
    if (!is_udim_pattern(input)) {
        if (is_udim_pattern(output))
            throw usage_error("output '" + printable(output) + "' names UDIM tiles; the input '"
                              + printable(input)
                              + "' names one file (give it the token too, e.g. "
                                "albedo.<UDIM>.exr)");
        make_mip_texture(input, output, opts);
        return;
    }
    if (!is_udim_pattern(output))
        throw usage_error("input '" + printable(input)
                          + "' is a UDIM set: the output names each tile too, e.g. -o "
                            "albedo.<UDIM>.tx");
    if (!opts.levels_pattern.empty() && !is_udim_pattern(opts.levels_pattern))
        throw usage_error("--levels with a UDIM set needs the token in its pattern too, e.g. "
                          "'albedo.<UDIM>.l#.exr'");
    const std::vector<int> tiles = udim_tiles(input);
    if (tiles.empty())
        throw Error(input, "no UDIM tile matches (files named with 1001, 1002, ... in place of "
                           "the token)");
    note(opts.notes, "UDIM set " + input + ": " + std::to_string(tiles.size()) + " tile"
                         + (tiles.size() == 1 ? "" : "s") + ", " + std::to_string(tiles.front())
                         + " to " + std::to_string(tiles.back()));
    // One tile after another, each on every thread (the output is the same
    // for any thread count); the run's output group makes the set whole or
    // leaves none of it.
    for (int t : tiles) {
        MipTextureOptions o = opts;
        if (!o.levels_pattern.empty())
            o.levels_pattern = udim_file(o.levels_pattern, t);
        make_mip_texture(udim_file(input, t), udim_file(output, t), o);
    }
}

} // namespace texkit
