// Direct OpenEXR reading and writing, used by io.cpp for .exr files.
// OpenEXR decompresses blocks on its own thread pool when many go through
// one readPixels call, and reads into our buffers without a whole-image
// copy; OIIO's generic path does neither. Files written with no or ZIP
// compression (the default) are encoded by texkit itself on its thread pool
// (exr_chunk.h: libdeflate, twice zlib's speed) and written through
// OpenEXR's core library; other compressions go through OpenEXR's C++
// writer. Rows are read and written in bands, so a pipeline need not hold a
// whole level in memory.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <OpenEXR/ImfForward.h>

#include "texkit/core/image.h"
#include "texkit/io/options.h"

#include "codec.h"

namespace texkit::detail {

// Reads the rows of level 0 of a scanline or tiled EXR, top to bottom, and
// then, if asked, the lower levels of a MIP-mapped one.
class ExrReader {
public:
    // `memory`: the file's bytes (stdin), or null to open `path`. The caller
    // keeps `memory` alive. `channel_names` in OIIO's order.
    ExrReader(const std::string& path, const std::vector<unsigned char>* memory);
    ~ExrReader();
    // False when this reader cannot deliver these channels at this size
    // (subsampled channels, a data window that differs): use OIIO instead.
    bool usable(int width, int height, const std::vector<std::string>& channel_names) const;
    // Reads rows [y0, y1) (0 = top of the data window) into dst, interleaved
    // floats in the order of `channel_names`.
    // The header as texkit sees it: channels in OIIO's order (R, G, B, A
    // first, then the rest by name, unlayered before layered), the pixel
    // type (float when channels differ), the oiio:ColorSpace string.
    codec::Header header_info() const;
    // The envmap attribute: 0 lat-long, 1 cube, -1 none.
    int envmap() const;
    // The float and float-vector attributes texkit writes ("texkit:...",
    // such as mksat's texkit:sat_offset).
    std::map<std::string, std::vector<float>> texkit_floats() const;
    void read_rows(int y0, int y1, const std::vector<std::string>& channel_names, int width,
                   float* dst);
    // The same as exact 32-bit integers (uint32 tables: floats would round
    // values over 2^24).
    void read_rows(int y0, int y1, const std::vector<std::string>& channel_names, int width,
                   uint32_t* dst);
    // After level 0: the levels below it of a MIPMAP tiled file (mkmip's
    // output), each like `level0` (channels by name, in its order) at the
    // level's size; empty for one level or RIPMAP levels. Reads no more
    // rows afterwards. Throws Error naming `path`.
    std::vector<Image> lower_levels(const Image& level0, const std::string& path,
                                    const Limits& limits);

private:
    void read_rows_as(int y0, int y1, const std::vector<std::string>& channel_names, int width,
                      void* dst, int pixel_type);
    std::unique_ptr<Imf::IStream> stream_;
    std::unique_ptr<Imf::InputFile> file_;
};

// Whether the file is an OpenEXR file (by its magic number).
bool is_exr_file(const std::string& path);

// Writes an EXR: one level (tiled or scanline) or a MIPMAP tiled file,
// level by level, each level in bands of whole tile rows, top to bottom.
class ExrWriter {
public:
    // `path`: the file to create; `target`: the name the user gave, which
    // errors name (path is a temporary name beside it). `levels`: the
    // size of each level (one entry: a plain image). `attributes`: header
    // strings. With `reserve_average`, an "oiio:AverageColor" string of
    // fixed width is reserved in the header and filled in by finish().
    ExrWriter(const std::string& target, const std::string& path,
              const std::vector<std::pair<int, int>>& levels, const Image& proto, DataFormat df,
              const WriteOptions& opts,
              const std::vector<std::pair<std::string, std::string>>& attributes,
              bool reserve_average);
    ~ExrWriter();
    int tile_height() const; // 0 for scanline files
    // Rows per band of `level` that give the file one whole-level write
    // gives: the writer decides per group of chunks whether ZIP pays.
    int group_rows(int level) const;
    // Rows [y0, y0 + band.height) of `level`; pixel values as they are stored.
    void write_band(int level, int y0, const Image& band);
    // The same from values already of the file's pixel type (uint32, float).
    void write_raw_band(int level, int y0, int width, int rows, const void* data);
    // Closes the file; fills the reserved average colour and, when the
    // options asked for one (content_hash), the SHA-1.
    void finish(const std::vector<double>& average, const std::string& sha1 = "");

private:
    std::string target_, path_;
    std::unique_ptr<Imf::TiledOutputFile> tiled_;
    std::unique_ptr<Imf::OutputFile> scan_;
    // Tiled files with no or ZIP compression: chunks encoded by texkit
    // (exr_chunk.h) and written through OpenEXR's core library.
    struct Direct;
    std::unique_ptr<Direct> direct_;
    int pixel_type_;
    int channels_;
    std::vector<std::string> names_;
    bool reserve_average_;
};

// The fixed-width text of an average colour ("+1.00000000e+00,...").
std::string average_color_text(const std::vector<double>& v);

} // namespace texkit::detail
