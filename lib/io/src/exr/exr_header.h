// texkit's own reading of an EXR header's attribute list, before OpenEXR
// reads it: OpenEXR sizes tables and buffers from what a header claims, so
// damaged sizes must be refused first (exr_precheck), and the writer finds
// the average colour it reserved there (find_string_attribute). One scan
// serves both.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "texkit/io/options.h"

namespace texkit::detail {

// One attribute as the file states it.
struct ExrAttribute {
    std::string name, type;
    int64_t size         = 0; // the size field, as claimed (may lie)
    std::size_t value_at = 0; // offset of the value in the bytes
    int part             = 0; // 0 in a single-part file
};

enum class ExrScanEnd {
    header_end,     // every part's attribute list read to its end
    bytes_end,      // the bytes ended, or stopped making sense, first
    too_many_parts, // more than max_parts part headers
    stopped,        // visit returned false
};

// Walks the attributes of `head` (the file's first bytes, from the magic
// number), calling visit for each. A chlist is skipped by its content (its
// names), every other value by its size field; visit sees the size before
// it is trusted. Names over 255 characters end the scan.
ExrScanEnd scan_exr_header(const std::vector<unsigned char>& head,
                           const std::function<bool(const ExrAttribute&)>& visit,
                           int max_parts = 1024);

// A little-endian 32-bit integer at p.
inline int32_t exr_int32(const unsigned char* p)
{
    return int32_t(uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16
                   | uint32_t(p[3]) << 24);
}

// Refuses (Error naming `file`) what OpenEXR would size from the header
// before texkit could check it: a data window or tile size over the limits,
// an attribute claiming more bytes than the file or the memory budget, more
// than 1024 parts. Returns quietly when the bytes end early or are not
// understood: OpenEXR then reports what is wrong.
void exr_precheck(const std::vector<unsigned char>& head, uint64_t file_size,
                  const Limits& limits, const std::string& file);

// Where the value of the string attribute `name` is in `head`; false when
// it is not there (or not whole).
bool find_string_attribute(const std::vector<unsigned char>& head, const std::string& name,
                           std::size_t& value_at, std::size_t& size);

} // namespace texkit::detail
