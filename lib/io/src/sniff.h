// What a file is, from its first bytes, and checks of the structure of
// formats whose readers would otherwise spend unbounded time or memory on a
// hostile file before saying it is bad.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace texkit::detail {

// The OIIO format name of a file from its magic bytes ("" if unknown).
std::string sniff_format(const std::vector<unsigned char>& head);

// The most scans a JPEG may have: libjpeg decodes the whole image once per
// progressive scan (a 507 kB file of 2000 scans took 105 s); encoders write
// about ten.
constexpr int max_jpeg_scans = 100;
// The most TIFF directories (subimages, MIP levels) examined.
constexpr int max_tiff_directories = 1024;

// Counts a JPEG's scans (SOS markers), walking its segments and entropy
// data; stops counting past max_jpeg_scans + 1.
int jpeg_scans(const std::vector<unsigned char>& file);
// Counts a TIFF's (or BigTIFF's) directories along the chain of next
// offsets; -1 if the chain loops, stops past max_tiff_directories + 1.
// `read(at, out, n)` reads n bytes at offset `at` of a file of `size`.
int tiff_directories(const std::function<bool(uint64_t, unsigned char*, std::size_t)>& read,
                     uint64_t size);

// What is wrong with a PSD's structure ("" if nothing): its header's
// channels and size against the composite image data the file holds (raw
// or PackBits; OpenImageIO reads a short file as black texels).
std::string psd_image_data_problem(
    const std::function<bool(uint64_t, unsigned char*, std::size_t)>& read, uint64_t size);

} // namespace texkit::detail
