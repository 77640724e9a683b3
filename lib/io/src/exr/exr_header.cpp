#include "exr/exr_header.h"

#include "texkit/core/error.h"

namespace texkit::detail {

ExrScanEnd scan_exr_header(const std::vector<unsigned char>& head,
                           const std::function<bool(const ExrAttribute&)>& visit, int max_parts)
{
    std::size_t pos = 8; // magic and version
    auto cstring    = [&](std::string& out) {
        out.clear();
        while (pos < head.size() && head[pos] != 0 && out.size() < 256)
            out.push_back(char(head[pos++]));
        if (pos >= head.size() || head[pos] != 0)
            return false;
        ++pos;
        return true;
    };
    // A multi-part file has one header per part, each ended by an empty
    // name, the list by one more.
    const bool multipart = head.size() > 5 && (head[5] & 0x10);
    ExrAttribute a;
    for (int attrs = 0; attrs < 100000; ++attrs) {
        if (pos < head.size() && head[pos] == 0) {
            ++pos; // the end of a part's header
            if (!multipart || pos >= head.size() || head[pos] == 0)
                return ExrScanEnd::header_end;
            if (++a.part >= max_parts)
                return ExrScanEnd::too_many_parts;
            continue;
        }
        if (!cstring(a.name) || a.name.empty() || !cstring(a.type) || pos + 4 > head.size())
            return ExrScanEnd::bytes_end;
        a.size = exr_int32(&head[pos]);
        pos += 4;
        a.value_at = pos;
        if (!visit(a))
            return ExrScanEnd::stopped;
        if (a.type == "chlist") { // by content: names, 16 bytes after each
            std::string ch;
            for (int n = 0;; ++n) {
                if (n == 4096 || !cstring(ch))
                    return ExrScanEnd::bytes_end;
                if (ch.empty())
                    break;
                pos += 16;
            }
            continue;
        }
        if (a.size < 0 || pos + uint64_t(a.size) > head.size())
            return ExrScanEnd::bytes_end;
        pos += std::size_t(a.size);
    }
    return ExrScanEnd::bytes_end;
}

void exr_precheck(const std::vector<unsigned char>& head, uint64_t file_size,
                  const Limits& limits, const std::string& file)
{
    const int64_t max       = limits.max_dimension;
    constexpr int max_parts = 1024;
    auto visit              = [&](const ExrAttribute& a) {
        const unsigned char* v = head.data() + a.value_at;
        const std::size_t left = head.size() - a.value_at;
        // OpenEXR reads a box2i or tiledesc by its type, whatever the size
        // field says (damaged files lie there), so check those first.
        if (a.name == "dataWindow" && a.type == "box2i" && left >= 16) {
            int64_t w = int64_t(exr_int32(v + 8)) - exr_int32(v) + 1;
            int64_t h = int64_t(exr_int32(v + 12)) - exr_int32(v + 4) + 1;
            if (w < 1 || h < 1)
                throw Error(file, "invalid data window (" + std::to_string(w) + "x"
                                                   + std::to_string(h) + ")");
            if (w > max || h > max)
                throw Error(file, "image is " + std::to_string(w) + "x" + std::to_string(h)
                                                   + ", larger than the limit of " + std::to_string(max)
                                                   + " texels per side");
        }
        if (a.name == "tiles" && a.type == "tiledesc" && left >= 9) {
            int64_t tw = int64_t(uint32_t(exr_int32(v))),
                    th = int64_t(uint32_t(exr_int32(v + 4)));
            if (tw < 1 || th < 1 || tw > max || th > max)
                throw Error(file, "invalid tile size " + std::to_string(tw) + "x"
                                                   + std::to_string(th));
        }
        // OpenEXR allocates an attribute's claimed size before reading it
        // (a chlist is read by its content).
        if (a.type != "chlist"
            && (a.size < 0 || uint64_t(a.size) > file_size
                || uint64_t(a.size) > limits.max_memory))
            throw Error(file, "header attribute '" + a.name + "' claims "
                                               + std::to_string(a.size) + " bytes, more than the file ("
                                               + std::to_string(file_size)
                                               + " bytes) or the memory budget holds");
        return true;
    };
    if (scan_exr_header(head, visit, max_parts) == ExrScanEnd::too_many_parts)
        throw Error(file, "has more than " + std::to_string(max_parts)
                              + " parts; texkit examines at most that many");
}

bool find_string_attribute(const std::vector<unsigned char>& head, const std::string& name,
                           std::size_t& value_at, std::size_t& size)
{
    bool found = false;
    scan_exr_header(head, [&](const ExrAttribute& a) {
        if (a.name != name || a.type != "string")
            return true;
        found    = a.size >= 0 && a.value_at + uint64_t(a.size) <= head.size();
        value_at = a.value_at;
        size     = std::size_t(std::max<int64_t>(a.size, 0));
        return false;
    });
    return found;
}

} // namespace texkit::detail
