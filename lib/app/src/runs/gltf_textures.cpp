// The glTF texture pass (gltf2ktx2): every image a material samples made a
// KTX2 in UASTC (KHR_texture_basisu), by the same MIP pipeline as mkmip,
// and the asset written again as one GLB (or a .gltf with one .bin).
//
// The asset is read whole and checked before any work: the GLB's chunks
// against its length, every buffer against its byteLength, every
// bufferView against its buffer, every index against its array. The
// output's buffer is built from the bufferViews something still points to
// (an image replaced with --no-fallback frees its PNG), each copied at a
// 4-byte boundary (glTF's accessor alignment holds within a view), then
// the new KTX2s; every "bufferView" in the JSON is renumbered to match.
#include "texkit/app/gltf_textures.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstring>
#include <deque>
#include <map>
#include <set>
#include <tuple>

#include <nlohmann/json.hpp>

#include "texkit/app/mkmip.h"
#include "texkit/core/error.h"
#include "texkit/io/io.h"
#include "texkit/io/outputs.h"

namespace texkit {

namespace {

using Json = nlohmann::ordered_json;

constexpr int max_json_depth       = 64;
constexpr uint32_t glb_magic       = 0x46546C67; // "glTF"
constexpr uint32_t chunk_json      = 0x4E4F534A; // "JSON"
constexpr uint32_t chunk_bin       = 0x004E4942; // "BIN\0"
const char* const basisu_extension = "KHR_texture_basisu";

// What an image is sampled as, which decides its KTX2's encoding.
enum class Use { colour, normal, data };

const char* use_text(Use u)
{
    return u == Use::colour ? "colour (sRGB)" : u == Use::normal ? "a normal map" : "data";
}

// A material's textureInfo by its key: the colour ones are sRGB in glTF
// and its extensions, the normal ones normal maps; every other texture
// (occlusion, metallic-roughness, clearcoat, transmission, thickness, ...)
// holds linear data.
Use use_of(const std::string& key)
{
    static const std::set<std::string> colour = {
        "baseColorTexture",     "emissiveTexture", "sheenColorTexture",
        "specularColorTexture", "diffuseTexture",  "specularGlossinessTexture"
    };
    if (key == "normalTexture" || key == "clearcoatNormalTexture")
        return Use::normal;
    return colour.count(key) ? Use::colour : Use::data;
}

uint32_t le32(const unsigned char* p)
{
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

void put32(std::string& s, uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        s += char(uint8_t(v >> (8 * i)));
}

// The asset as read: its JSON and every buffer's bytes.
struct Asset {
    std::string name;   // the input as given, for messages
    std::string folder; // where its relative URIs point ("" for stdin)
    Json json;
    std::vector<std::vector<uint8_t>> buffers;
    Limits limits;

    [[noreturn]] void fail(const std::string& what) const { throw Error(name, what); }

    // The array at `key` of the root (empty when absent).
    const Json& array(const char* key) const
    {
        static const Json empty = Json::array();
        auto it                 = json.find(key);
        if (it == json.end())
            return empty;
        if (!it->is_array())
            fail(std::string("its ") + key + " is not an array");
        return *it;
    }
    // obj[key] as a whole number below `bound` (absent: `fallback`, or an
    // error when there is none).
    uint64_t number(const Json& obj, const char* key, const std::string& where, uint64_t bound,
                    int64_t fallback = -1) const
    {
        auto it = obj.find(key);
        if (it == obj.end()) {
            if (fallback < 0)
                fail(where + " has no " + key);
            return uint64_t(fallback);
        }
        if (!it->is_number_unsigned() || it->get<uint64_t>() >= bound)
            fail(where + "." + key + " is " + printable(it->dump())
                 + "; expected a whole number below " + std::to_string(bound));
        return it->get<uint64_t>();
    }
};

Json parse_json(const std::string& name, const unsigned char* p, std::size_t n)
{
    std::size_t at = 0;
    if (n >= 3 && p[0] == 0xEF && p[1] == 0xBB && p[2] == 0xBF)
        at = 3; // a byte-order mark (glTF forbids it; tolerated on reading)
    while (at < n && (p[at] == ' ' || p[at] == '\n' || p[at] == '\r' || p[at] == '\t'))
        ++at;
    if (at == n || p[at] != '{')
        throw Error(name,
                    "is neither a GLB (it would begin \"glTF\") nor a .gltf's JSON object");
    try {
        Json j = Json::parse(p + at, p + n, [&](int depth, Json::parse_event_t, Json&) {
            if (depth > max_json_depth)
                throw Error(name, "its JSON nests deeper than " + std::to_string(max_json_depth)
                                      + " levels; not a glTF");
            return true;
        });
        if (!j.is_object())
            throw Error(name, "its JSON is not an object; not a glTF");
        return j;
    } catch (const Json::exception& e) {
        std::string what = e.what();
        auto close       = what.find("] ");
        if (close != std::string::npos)
            what = what.substr(close + 2); // nlohmann's "[json.exception...] " tag
        throw Error(name, "is not valid glTF JSON: " + what);
    }
}

std::vector<uint8_t> base64_decode(const Asset& a, const std::string& text, std::size_t from,
                                   const std::string& where)
{
    static const auto table = [] {
        std::array<int8_t, 256> t;
        t.fill(-1);
        const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        for (int i = 0; i < 64; ++i)
            t[uint8_t(digits[i])] = int8_t(i);
        return t;
    }();
    std::vector<uint8_t> out;
    out.reserve((text.size() - from) / 4 * 3);
    uint32_t acc = 0;
    int bits = 0, pad = 0;
    for (std::size_t i = from; i < text.size(); ++i) {
        const uint8_t c = uint8_t(text[i]);
        if (c == '=') {
            ++pad;
            continue;
        }
        if (table[c] < 0 || pad)
            a.fail(where + " is a data URI whose base64 has '"
                   + printable(std::string(1, char(c))) + "' at " + std::to_string(i));
        acc = acc << 6 | uint32_t(table[c]);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(uint8_t(acc >> bits));
        }
    }
    if (pad > 2 || bits >= 6)
        a.fail(where + " is a data URI whose base64 is cut short");
    return out;
}

// The bytes a URI names: a base64 data URI, or a file beside the asset.
std::vector<uint8_t> uri_bytes(const Asset& a, const std::string& uri, const std::string& where,
                               std::string* file = nullptr)
{
    if (uri.rfind("data:", 0) == 0) {
        auto comma = uri.find(',');
        if (comma == std::string::npos || uri.compare(comma - 7, 7, ";base64") != 0)
            a.fail(where + " is a data URI that is not base64");
        if ((uri.size() - comma) / 4 * 3 > a.limits.max_memory)
            a.fail(where + "'s data URI is larger than the memory budget; raise "
                   + option("max-memory"));
        return base64_decode(a, uri, comma + 1, where);
    }
    // A URI reference relative to the asset: %XX escapes decoded; no
    // scheme (http:, file:) and no absolute path, which glTF does not allow.
    auto colon = uri.find(':');
    if (uri.empty() || uri[0] == '/' || (colon != std::string::npos && uri.find('/') > colon))
        a.fail(where + " names '" + printable(uri)
               + "'; texkit reads data URIs and files relative to the asset only");
    std::string path;
    for (std::size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(uint8_t(uri[i + 1]))
            && std::isxdigit(uint8_t(uri[i + 2]))) {
            path += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            path += uri[i];
        }
    }
    if (path.find('\0') != std::string::npos)
        a.fail(where + " names a file with a NUL byte in its name");
    if (a.folder.empty())
        a.fail(where + " is the file '" + printable(path)
               + "', but the asset came on standard input: give its file name instead, so "
                 "that its files can be found");
    const std::string full = a.folder == "." ? path : a.folder + "/" + path;
    if (file)
        *file = full;
    std::vector<unsigned char> bytes = read_file_bytes(full, a.limits.max_memory);
    return std::vector<uint8_t>(bytes.begin(), bytes.end());
}

Asset read_asset(const std::string& path, const Limits& limits)
{
    Asset a;
    a.name                           = path;
    a.limits                         = limits;
    a.folder                         = path == "-" ? "" : folder_name(path);
    std::vector<unsigned char> bytes = read_file_bytes(path, limits.max_memory);
    if (bytes.empty())
        a.fail("is empty; expected a .gltf or a .glb");
    std::vector<uint8_t> bin;
    bool has_bin = false;
    if (bytes.size() >= 4 && le32(bytes.data()) == glb_magic) {
        const std::size_t n = bytes.size();
        if (n < 20)
            a.fail("is a GLB cut short (" + std::to_string(n)
                   + " bytes; its header and first chunk header take 20)");
        const uint32_t version = le32(&bytes[4]), length = le32(&bytes[8]);
        if (version != 2)
            a.fail("is a GLB of version " + std::to_string(version)
                   + "; glTF 2.0's binary container is version 2");
        if (length > n || length < 20)
            a.fail("is a GLB cut short: its header says " + std::to_string(length)
                   + " bytes, the file has " + std::to_string(n));
        const uint32_t json_length = le32(&bytes[12]);
        if (le32(&bytes[16]) != chunk_json)
            a.fail("is a GLB whose first chunk is not its JSON");
        if (json_length > length - 20)
            a.fail("is a GLB whose JSON chunk (" + std::to_string(json_length)
                   + " bytes) runs past its end");
        a.json               = parse_json(path, &bytes[20], json_length);
        const std::size_t at = 20 + std::size_t(json_length);
        if (length - at >= 8 && le32(&bytes[at + 4]) == chunk_bin) {
            const uint32_t bin_length = le32(&bytes[at]);
            if (bin_length > length - at - 8)
                a.fail("is a GLB whose BIN chunk (" + std::to_string(bin_length)
                       + " bytes) runs past its end");
            bin.assign(&bytes[at + 8], &bytes[at + 8] + bin_length);
            has_bin = true;
        }
    } else {
        a.json = parse_json(path, bytes.data(), bytes.size());
    }
    bytes      = {};
    auto asset = a.json.find("asset");
    if (asset == a.json.end() || !asset->is_object() || !asset->contains("version")
        || !(*asset)["version"].is_string())
        a.fail("has no asset.version; not a glTF");
    const std::string version = (*asset)["version"];
    if (version.rfind("2.", 0) != 0)
        a.fail("is glTF " + printable(version) + "; texkit reads glTF 2.0");
    for (const char* ext : { "EXT_meshopt_compression", "KHR_meshopt_compression" })
        for (const Json& used : a.array("extensionsUsed"))
            if (used == ext)
                a.fail(std::string("uses ") + ext
                       + ", whose bufferViews point into buffers by offset; texkit does not "
                         "rewrite those (decompress the meshes first)");
    const Json& buffers = a.array("buffers");
    for (std::size_t i = 0; i < buffers.size(); ++i) {
        const std::string where = "buffers[" + std::to_string(i) + "]";
        if (!buffers[i].is_object())
            a.fail(where + " is not an object");
        const uint64_t length = a.number(buffers[i], "byteLength", where, uint64_t(1) << 53);
        std::vector<uint8_t> data;
        auto uri = buffers[i].find("uri");
        if (uri == buffers[i].end()) {
            if (i != 0 || !has_bin)
                a.fail(where + " has no uri and is not a GLB's BIN chunk");
            data = std::move(bin);
        } else {
            if (!uri->is_string())
                a.fail(where + ".uri is not a string");
            data = uri_bytes(a, *uri, where);
        }
        if (data.size() < length)
            a.fail(where + " holds " + std::to_string(data.size())
                   + " bytes; its byteLength says " + std::to_string(length));
        data.resize(std::size_t(length)); // a BIN chunk's padding dropped
        a.buffers.push_back(std::move(data));
    }
    // Every bufferView inside its buffer, before anything is copied.
    const Json& views = a.array("bufferViews");
    for (std::size_t v = 0; v < views.size(); ++v) {
        const std::string where = "bufferViews[" + std::to_string(v) + "]";
        if (!views[v].is_object())
            a.fail(where + " is not an object");
        const auto b = a.number(views[v], "buffer", where, a.buffers.size());
        const auto o = a.number(views[v], "byteOffset", where, uint64_t(1) << 53, 0);
        const auto n = a.number(views[v], "byteLength", where, uint64_t(1) << 53);
        if (o > a.buffers[b].size() || n > a.buffers[b].size() - o)
            a.fail(where + " (" + std::to_string(n) + " bytes at " + std::to_string(o)
                   + ") runs past the end of buffers[" + std::to_string(b) + "] ("
                   + std::to_string(a.buffers[b].size()) + " bytes)");
    }
    return a;
}

// A bufferView's bytes (checked by read_asset).
std::pair<const uint8_t*, std::size_t> view_bytes(const Asset& a, std::size_t v)
{
    const Json& view = a.json["bufferViews"][v];
    const auto b     = view["buffer"].get<std::size_t>();
    const auto o     = view.value("byteOffset", std::size_t(0));
    return { a.buffers[b].data() + o, view["byteLength"].get<std::size_t>() };
}

// An image a material samples, and what the pass makes of it.
struct ImageJob {
    Use use;
    std::string first_use;       // the JSON pointer of the first textureInfo
    Wrap2D wrap;                 // the first texture's sampler
    std::string name;            // for messages: the file, or the asset and index
    std::vector<uint8_t> source; // the PNG/JPEG bytes
    std::vector<uint8_t> ktx2;
};

Wrap gl_wrap(const Asset& a, const Json& sampler, const char* key, const std::string& where)
{
    const uint64_t mode = a.number(sampler, key, where, 1u << 31, 10497);
    return mode == 33071 ? Wrap::clamp : mode == 33648 ? Wrap::mirror : Wrap::periodic;
}

// Every textureInfo under `j` (an object with "index", under a key ending
// in "Texture"), with its key and JSON pointer.
void texture_infos(const Json& j, const std::string& pointer,
                   std::vector<std::tuple<std::string, std::string, const Json*>>& out)
{
    if (j.is_array()) {
        for (std::size_t i = 0; i < j.size(); ++i)
            texture_infos(j[i], pointer + "/" + std::to_string(i), out);
        return;
    }
    if (!j.is_object())
        return;
    for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& key = it.key();
        const std::string at   = pointer + "/" + key;
        if (key.size() > 7 && key.compare(key.size() - 7, 7, "Texture") == 0 && it->is_object()
            && it->contains("index"))
            out.emplace_back(key, at, &*it);
        else
            texture_infos(*it, at, out);
    }
}

// The image's format from its first bytes: "image/png", "image/jpeg",
// "image/ktx2" or "".
std::string sniff_mime(const std::vector<uint8_t>& b)
{
    static const uint8_t png[]  = { 0x89, 'P', 'N', 'G' };
    static const uint8_t ktx2[] = { 0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB };
    if (b.size() >= 4 && std::memcmp(b.data(), png, 4) == 0)
        return "image/png";
    if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF)
        return "image/jpeg";
    if (b.size() >= 8 && std::memcmp(b.data(), ktx2, 8) == 0)
        return "image/ktx2";
    return "";
}

// Every integer "bufferView" member under `j`, renumbered by `map` (absent
// from it: left; `used` instead collects them when given).
void visit_buffer_views(Json& j, const std::map<uint64_t, uint64_t>* map,
                        std::set<uint64_t>* used)
{
    if (j.is_array()) {
        for (Json& e : j)
            visit_buffer_views(e, map, used);
        return;
    }
    if (!j.is_object())
        return;
    for (auto it = j.begin(); it != j.end(); ++it) {
        if (it.key() == "bufferView" && it->is_number_unsigned()) {
            const uint64_t v = it->get<uint64_t>();
            if (used)
                used->insert(v);
            if (map && map->count(v))
                *it = map->at(v);
        } else {
            visit_buffer_views(*it, map, used);
        }
    }
}

void add_extension_name(Json& root, const char* list)
{
    Json& names = root[list];
    if (!names.is_array())
        names = Json::array();
    if (std::find(names.begin(), names.end(), basisu_extension) == names.end())
        names.push_back(basisu_extension);
}

} // namespace

void convert_gltf_textures(const std::string& input, const std::string& output,
                           const GltfTextureOptions& opts)
{
    const bool named_gltf =
        output.size() > 5 && output.compare(output.size() - 5, 5, ".gltf") == 0;
    const std::string container = !opts.container.empty() ? opts.container
                                  : named_gltf            ? "gltf"
                                                          : "glb";
    if (container == "gltf" && (output == "-" || output.rfind("/dev/", 0) == 0))
        throw usage_error(
            "a .gltf output has a .bin beside it; standard output and devices take "
            "GLB (leave out --format gltf)");
    if (opts.resize != "mult4" && opts.resize != "pow2")
        throw usage_error(
            "--resize is mult4 or pow2 (KHR_texture_basisu needs multiples of 4)");
    OutputGroup outputs; // the .gltf and its .bin: both or neither

    Asset a               = read_asset(input, opts.read.limits);
    Json& root            = a.json;
    const Json& images    = a.array("images");
    const Json& textures  = a.array("textures");
    const Json& samplers  = a.array("samplers");
    const Json& materials = a.array("materials");
    note(opts.read.notes, "reading " + input + ": glTF "
                              + root["asset"]["version"].get<std::string>() + ", "
                              + std::to_string(materials.size()) + " materials, "
                              + std::to_string(textures.size()) + " textures, "
                              + std::to_string(images.size()) + " images");

    // What each image is sampled as; a second, different use is refused.
    std::map<uint64_t, ImageJob> jobs;
    std::vector<std::tuple<std::string, std::string, const Json*>> infos;
    texture_infos(materials, "/materials", infos);
    for (const auto& [key, pointer, info] : infos) {
        const uint64_t t     = a.number(*info, "index", pointer, textures.size());
        const Json& tex      = textures[t];
        const std::string tw = "textures[" + std::to_string(t) + "]";
        if (!tex.is_object())
            a.fail(tw + " is not an object");
        if (!tex.contains("source")
            || (tex.contains("extensions") && tex["extensions"].contains(basisu_extension)))
            continue; // no PNG/JPEG source, or one that is a KTX2 already
        const uint64_t i = a.number(tex, "source", tw, images.size());
        const Use use    = use_of(key);
        auto it          = jobs.find(i);
        if (it != jobs.end()) {
            if (it->second.use != use)
                a.fail(
                    "images[" + std::to_string(i) + "] is sampled as "
                    + use_text(it->second.use) + " (" + it->second.first_use + ") and as "
                    + use_text(use) + " (" + pointer
                    + "); a KTX2 holds sRGB colour, normals or linear data, not two of them: "
                      "give each use an image of its own");
            continue;
        }
        ImageJob job;
        job.use       = use;
        job.first_use = pointer;
        job.wrap      = { Wrap::periodic, Wrap::periodic };
        if (tex.contains("sampler")) {
            const uint64_t s     = a.number(tex, "sampler", tw, samplers.size());
            const std::string sw = "samplers[" + std::to_string(s) + "]";
            job.wrap             = { gl_wrap(a, samplers[s], "wrapS", sw),
                                     gl_wrap(a, samplers[s], "wrapT", sw) };
        }
        jobs.emplace(i, std::move(job));
    }

    // Each image's bytes, then its KTX2 (once, however many textures use it).
    std::size_t done = 0, source_bytes = 0, ktx2_bytes = 0;
    for (auto it = jobs.begin(); it != jobs.end();) {
        const uint64_t i     = it->first;
        ImageJob& job        = it->second;
        const Json& image    = images[i];
        const std::string iw = "images[" + std::to_string(i) + "]";
        if (!image.is_object())
            a.fail(iw + " is not an object");
        job.name = input + " (" + iw + ")";
        if (image.contains("bufferView")) {
            const auto v = a.number(image, "bufferView", iw, a.array("bufferViews").size());
            const auto [p, n] = view_bytes(a, v);
            job.source.assign(p, p + n);
        } else if (image.contains("uri") && image["uri"].is_string()) {
            std::string file;
            job.source = uri_bytes(a, image["uri"], iw, &file);
            if (!file.empty())
                job.name = file;
        } else {
            a.fail(iw + " has neither a uri nor a bufferView");
        }
        const std::string mime = sniff_mime(job.source);
        if (mime == "image/ktx2") { // a KTX2 already: kept as it is
            note(opts.read.notes, iw + " is a KTX2 already; kept as it is");
            it = jobs.erase(it);
            continue;
        }
        MipTextureOptions mo;
        mo.read             = opts.read;
        mo.read.data        = job.use != Use::colour;
        mo.write            = opts.write;
        mo.write.format     = "ktx2";
        mo.write.gpu_format = job.use == Use::colour ? "uastc-srgb"
                              : job.use == Use::data ? "uastc"
                              : opts.normal_rgb      ? "uastc"
                                                     : "uastc-normal";
        mo.normal_map       = job.use == Use::normal;
        mo.resize           = opts.resize;
        mo.pyramid.wrap     = job.wrap;
        mo.wrap_given       = true;
        mo.notes            = opts.read.notes;
        MemoryOutput ktx2(output + "#images" + std::to_string(i) + ".ktx2");
        if (opts.write.notes) // "wrote NAME#imagesI.ktx2: ..." says what was made
            mo.write.notes = [&, made = iw + "'s KTX2"](const std::string& line) {
                std::string text = line;
                if (text.rfind("wrote " + ktx2.name(), 0) == 0)
                    text = "made " + made + text.substr(6 + ktx2.name().size());
                opts.write.notes(text);
            };
        note(opts.read.notes, iw + ", " + use_text(job.use) + " (" + job.first_use
                                  + "): " + mo.write.gpu_format);
        make_mip_texture_from_memory(std::vector<unsigned char>(job.source.begin(),
                                                                job.source.end()),
                                     job.name, ktx2.name(), mo);
        job.ktx2 = ktx2.bytes();
        source_bytes += job.source.size();
        ktx2_bytes += job.ktx2.size();
        report(opts.progress, double(++done) / double(jobs.size()));
        ++it;
    }

    // The JSON of the output: each converted image's KTX2 as a new image
    // (the original kept as the fallback source) or in its place; images
    // with a URI embedded, as a GLB holds them.
    Json no_images   = Json::array();
    Json& out_images = root.contains("images") ? root["images"] : no_images;
    std::map<uint64_t, uint64_t> ktx2_image; // source image -> its KTX2's image
    std::vector<std::pair<uint64_t, const std::vector<uint8_t>*>> blobs; // image, bytes
    for (auto& [i, job] : jobs) {
        Json& image = out_images[i];
        if (opts.fallback) {
            Json k = Json::object();
            if (image.contains("name"))
                k["name"] = image["name"];
            k["mimeType"] = "image/ktx2";
            ktx2_image[i] = out_images.size();
            blobs.push_back({ out_images.size(), &job.ktx2 });
            out_images.push_back(k);
        } else {
            image.erase("uri");
            image.erase("bufferView");
            image["mimeType"] = "image/ktx2";
            ktx2_image[i]     = i;
            blobs.push_back({ i, &job.ktx2 });
        }
    }
    // Fallback (and unconverted) images with a URI: their bytes embedded.
    std::deque<std::vector<uint8_t>> embedded; // (a deque: the pointers stay valid)
    for (std::size_t i = 0; i < out_images.size(); ++i) {
        Json& image = out_images[i];
        if (!image.is_object() || !image.contains("uri"))
            continue;
        const std::string iw = "images[" + std::to_string(i) + "]";
        if (!image["uri"].is_string())
            a.fail(iw + ".uri is not a string");
        auto job = jobs.find(i);
        embedded.push_back(job != jobs.end() ? job->second.source
                                             : uri_bytes(a, image["uri"], iw));
        if (!image.contains("mimeType")) {
            const std::string mime = sniff_mime(embedded.back());
            image["mimeType"]      = mime.empty() ? "image/png" : mime;
        }
        image.erase("uri");
        blobs.push_back({ i, &embedded.back() });
    }
    for (const auto& [i, ktx] : ktx2_image) {
        for (std::size_t t = 0; t < textures.size(); ++t) {
            Json& tex = root["textures"][t];
            if (!tex.is_object() || !tex.contains("source") || tex["source"] != i
                || (tex.contains("extensions") && tex["extensions"].contains(basisu_extension)))
                continue;
            if (tex.contains("extensions") && !tex["extensions"].is_object())
                a.fail("textures[" + std::to_string(t) + "].extensions is not an object");
            tex["extensions"][basisu_extension] = Json { { "source", ktx } };
            if (!opts.fallback)
                tex.erase("source");
        }
    }
    if (!jobs.empty()) {
        add_extension_name(root, "extensionsUsed");
        if (!opts.fallback)
            add_extension_name(root, "extensionsRequired");
    }

    // One buffer: the bufferViews still pointed to, then the new images.
    std::set<uint64_t> used;
    visit_buffer_views(root, nullptr, &used);
    std::string bin;
    auto append = [&](const uint8_t* p, std::size_t n) {
        while (bin.size() % 4)
            bin += '\0';
        const std::size_t at = bin.size();
        bin.append(reinterpret_cast<const char*>(p), n);
        return at;
    };
    Json views = Json::array();
    std::map<uint64_t, uint64_t> renumber;
    for (uint64_t v : used) {
        if (v >= a.array("bufferViews").size())
            a.fail("a bufferView index " + std::to_string(v) + " is past bufferViews' "
                   + std::to_string(a.array("bufferViews").size()));
        const auto [p, n]  = view_bytes(a, std::size_t(v));
        Json view          = a.json["bufferViews"][v];
        view["buffer"]     = 0;
        view["byteOffset"] = append(p, n);
        renumber[v]        = views.size();
        views.push_back(view);
    }
    visit_buffer_views(root, &renumber, nullptr);
    for (const auto& [i, bytes] : blobs) {
        Json view                   = Json::object();
        view["buffer"]              = 0;
        view["byteOffset"]          = append(bytes->data(), bytes->size());
        view["byteLength"]          = bytes->size();
        out_images[i]["bufferView"] = views.size();
        views.push_back(view);
    }
    while (bin.size() % 4)
        bin += '\0';
    std::string bin_name;
    if (views.empty()) {
        root.erase("bufferViews");
        root.erase("buffers");
    } else {
        root["bufferViews"] = views;
        Json buffer         = Json::object();
        if (container == "gltf") {
            bin_name      = output.substr(0, output.size() - (named_gltf ? 5 : 0)) + ".bin";
            buffer["uri"] = base_name(bin_name);
        }
        buffer["byteLength"] = bin.size();
        root["buffers"]      = Json::array({ buffer });
    }

    std::string text;
    try {
        text = root.dump(container == "gltf" ? 2 : -1);
    } catch (const Json::exception& e) {
        a.fail(std::string("holds a string that is not UTF-8: ") + e.what());
    }
    if (container == "gltf") {
        write_text(bin_name, bin);
        write_text(output, text + "\n");
        note(opts.read.notes, "wrote " + output + " and " + bin_name + " ("
                                  + std::to_string(bin.size()) + " bytes)");
    } else {
        while (text.size() % 4)
            text += ' ';
        if (20 + uint64_t(text.size()) + 8 + bin.size() > 0xFFFFFFFFu)
            throw Error(output, "would be over 4 GB, more than a GLB holds; write a .gltf");
        std::string glb;
        put32(glb, glb_magic);
        put32(glb, 2);
        put32(glb, uint32_t(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size())));
        put32(glb, uint32_t(text.size()));
        put32(glb, chunk_json);
        glb += text;
        if (!bin.empty()) {
            put32(glb, uint32_t(bin.size()));
            put32(glb, chunk_bin);
            glb += bin;
        }
        write_text(output, glb);
        note(opts.read.notes,
             "wrote " + output + ": GLB of " + std::to_string(glb.size()) + " bytes");
    }
    note(opts.read.notes,
         std::to_string(jobs.size()) + " images to KTX2: " + std::to_string(source_bytes)
             + " bytes as PNG/JPEG, " + std::to_string(ktx2_bytes) + " as KTX2");
    outputs.publish();
}

} // namespace texkit
