#include "sniff.h"

#include <cstring>
#include <set>

namespace texkit::detail {

std::string sniff_format(const std::vector<unsigned char>& d)
{
    auto starts = [&](const char* magic, std::size_t n) {
        return d.size() >= n && std::memcmp(d.data(), magic, n) == 0;
    };
    if (starts("\x76\x2f\x31\x01", 4))
        return "openexr";
    if (starts("\x89PNG", 4))
        return "png";
    if (starts("II*\0", 4) || starts("MM\0*", 4) || starts("II+\0", 4) || starts("MM\0+", 4))
        return "tiff";
    if (starts("\xff\xd8\xff", 3))
        return "jpeg";
    if (starts("#?RADIANCE", 10) || starts("#?RGBE", 6))
        return "hdr";
    if (starts("SDPX", 4) || starts("XPDS", 4))
        return "dpx";
    if (starts("GIF8", 4))
        return "gif";
    if (starts("DDS ", 4))
        return "dds";
    if (starts("\xABKTX 20\xBB\r\n\x1A\n", 12))
        return "ktx2";
    if (starts("\xABKTX 11\xBB\r\n\x1A\n", 12))
        return "ktx";
    if (starts("8BPS", 4))
        return "psd";
    if (starts("BM", 2))
        return "bmp";
    if (d.size() >= 2 && d[0] == 'P' && d[1] >= '1' && d[1] <= '6')
        return "pnm";
    return "";
}

int jpeg_scans(const std::vector<unsigned char>& f)
{
    int scans     = 0;
    std::size_t p = 2; // after SOI
    while (p + 4 <= f.size() && scans <= max_jpeg_scans) {
        if (f[p] != 0xFF) {
            ++p; // stray bytes between segments: libjpeg skips them too
            continue;
        }
        unsigned char m = f[p + 1];
        if (m == 0xFF) { // fill byte
            ++p;
            continue;
        }
        if (m == 0xD9) // EOI
            break;
        if (m == 0x01 || (m >= 0xD0 && m <= 0xD7)) { // no length
            p += 2;
            continue;
        }
        std::size_t len = std::size_t(f[p + 2]) << 8 | f[p + 3];
        p += 2 + len;
        if (m != 0xDA)
            continue;
        ++scans;
        // Entropy-coded data: runs until a marker other than a stuffed
        // 0xFF00 or a restart marker.
        while (p + 1 < f.size()
               && !(f[p] == 0xFF && f[p + 1] != 0 && !(f[p + 1] >= 0xD0 && f[p + 1] <= 0xD7)))
            ++p;
    }
    return scans;
}

int tiff_directories(const std::function<bool(uint64_t, unsigned char*, std::size_t)>& read,
                     uint64_t size)
{
    unsigned char h[16];
    if (size < 16 || !read(0, h, 16))
        return 0;
    const bool le = h[0] == 'I', big = h[2] == 43 || h[3] == 43;
    auto value = [&](const unsigned char* b, int bytes) {
        uint64_t v = 0;
        for (int i = 0; i < bytes; ++i)
            v |= uint64_t(b[le ? i : bytes - 1 - i]) << (8 * i);
        return v;
    };
    const int count_bytes = big ? 8 : 2, entry = big ? 20 : 12, next = big ? 8 : 4;
    uint64_t ifd = big ? value(h + 8, 8) : value(h + 4, 4);
    std::set<uint64_t> seen;
    int n = 0;
    unsigned char b[8];
    while (ifd != 0 && n <= max_tiff_directories) {
        if (!seen.insert(ifd).second)
            return -1;
        if (ifd + count_bytes > size || !read(ifd, b, std::size_t(count_bytes)))
            break; // the reader reports the damage
        uint64_t entries = value(b, count_bytes);
        ++n;
        if (entries > size)
            break;
        uint64_t at = ifd + count_bytes + entries * entry;
        if (at + next > size || !read(at, b, std::size_t(next)))
            break;
        ifd = value(b, next);
    }
    return n;
}

std::string psd_image_data_problem(
    const std::function<bool(uint64_t, unsigned char*, std::size_t)>& read, uint64_t size)
{
    unsigned char h[26];
    if (size < 26 || !read(0, h, 26))
        return "is shorter than a PSD header (26 bytes)";
    auto be = [](const unsigned char* b, int bytes) {
        uint64_t v = 0;
        for (int i = 0; i < bytes; ++i)
            v = v << 8 | b[i];
        return v;
    };
    const bool psb    = be(h + 4, 2) == 2;
    const uint64_t nc = be(h + 12, 2), height = be(h + 14, 4), width = be(h + 18, 4),
                   depth = be(h + 22, 2);
    if (nc < 1 || nc > 56 || height < 1 || width < 1
        || !(depth == 1 || depth == 8 || depth == 16 || depth == 32))
        return "has a PSD header of " + std::to_string(nc) + " channels, "
               + std::to_string(width) + "x" + std::to_string(height) + " at "
               + std::to_string(depth) + " bits, which no PSD holds";
    // Three sections, each a length and its bytes, then the composite image.
    uint64_t at = 26;
    for (int section = 0; section < 3; ++section) {
        const int len_bytes = section == 2 && psb ? 8 : 4;
        unsigned char b[8];
        if (at + len_bytes > size || !read(at, b, std::size_t(len_bytes)))
            return "ends inside its PSD sections: the file is truncated";
        const uint64_t len = be(b, len_bytes);
        if (len > size)
            return "has a PSD section longer than the file: it is damaged";
        at += len_bytes + len;
    }
    unsigned char b[2];
    if (at + 2 > size || !read(at, b, 2))
        return "ends before its PSD image data: the file is truncated";
    at += 2;
    const uint64_t compression = be(b, 2), rows = nc * height;
    const uint64_t row_bytes = (width * depth + 7) / 8;
    uint64_t need            = 0;
    if (compression == 0) {
        need = rows * row_bytes;
    } else if (compression == 1) { // PackBits: a byte count per row, then the rows
        const int count_bytes = psb ? 4 : 2;
        need                  = rows * count_bytes;
        if (at + need > size)
            return "ends inside its PSD row table: the file is truncated";
        std::vector<unsigned char> table(static_cast<std::size_t>(need));
        if (!read(at, table.data(), table.size()))
            return "ends inside its PSD row table: the file is truncated";
        for (uint64_t r = 0; r < rows; ++r)
            need += be(&table[std::size_t(r) * count_bytes], count_bytes);
    } else {
        return ""; // zip: its reader checks its own stream
    }
    if (at + need > size)
        return "holds " + std::to_string(size - at)
               + " bytes of PSD image data where its header (" + std::to_string(nc)
               + " channels of " + std::to_string(width) + "x" + std::to_string(height)
               + ") needs " + std::to_string(need) + ": the file is truncated";
    return "";
}

} // namespace texkit::detail
