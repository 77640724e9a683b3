// Reading and writing images: files, stdin/stdout ("-"), limits, atomic
// output.
//
// Reading: the format is found from the file's magic bytes; "-" reads
// standard input whole into memory. OpenEXR files are read through OpenEXR
// (band by band), PNG through libpng, every other format through
// OpenImageIO's module (loaded on first use; lib/io/src/plugin.h). Image sizes are checked
// against Limits after the header is read (for EXR, texkit's own pre-check of the header's
// sizes comes first) and before any pixel is.
//
// Writing: the format comes from WriteOptions::format, else the file's
// extension; "-" writes EXR unless format says otherwise. A file is written
// unnamed in the output's folder and linked into place only when complete
// (lib/io/src/output_file.h); standard output, devices and pipes get the
// whole encoded file only on success, never a partial one. On failure,
// nothing is left behind.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/io/options.h"
#include "texkit/io/outputs.h"

namespace texkit {

// Reads the first subimage, top MIP level, all channels.
Image read_image(const std::string& path, const ReadOptions& opts = {});
// The same from the bytes of a file held in memory; `name` is the name
// messages use (the fuzz target reads this way).
Image read_image_from_memory(std::vector<unsigned char> bytes, const std::string& name,
                             const ReadOptions& opts = {});

// A whole file's bytes ("-": standard input; a pipe or FIFO read as a
// stream), at most `max_bytes` (else an Error saying to raise
// --max-memory); recorded as an input of the open OutputGroup. For files
// that are not images (a glTF and the buffers it names).
std::vector<unsigned char> read_file_bytes(const std::string& path, uint64_t max_bytes);

// Reads an image in bands of rows, top to bottom, so that a pipeline need
// not hold it whole. EXR files are read band by band; other formats are
// read whole on the first call and handed out in bands.
class RowReader {
public:
    // Opens the file ("-": stdin), reads its header, checks the limits.
    RowReader(const std::string& path, const ReadOptions& opts);
    // From a whole file's bytes in memory, named `name` in messages.
    RowReader(std::vector<unsigned char> bytes, const std::string& name,
              const ReadOptions& opts);
    ~RowReader();
    RowReader(const RowReader&)            = delete;
    RowReader& operator=(const RowReader&) = delete;

    // Size, channels, colour tags and storage type; no pixels.
    const Image& header() const;
    // The next `rows` rows as a width x rows image, converted as ReadOptions
    // says (linear light for colour images; NaN policy applied).
    Image read_band(int rows);
    // The float and float-vector attributes texkit writes ("texkit:...",
    // such as mksat's texkit:sat_offset); EXR only, else empty.
    const std::map<std::string, std::vector<float>>& texkit_floats() const;
    // The whole image as exact 32-bit integers, for a uint32 table (floats
    // would round values over 2^24). Only EXR stores them: throws Error for
    // any other file.
    void read_uint32(uint32_t* dst);
    // Rows [y0, y0 + rows), converted as read_band's, in any order and
    // without moving read_band's place (a periodic filter wants the last
    // rows first): an EXR reads just them; other formats are read whole.
    Image read_rows(int y0, int rows);
    // Once all of level 0 is read: the levels below it of a MIP-mapped EXR
    // (mkmip's output) from the same open file (stdin too), each like
    // `level0` (channels by name, in its order) at the level's size, as
    // stored: no colour conversion, clamp or NaN repair. Empty when the
    // file is not an EXR, has one level or RIPMAP levels. Throws Error.
    std::vector<Image> read_lower_levels(const Image& level0);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Throws Error naming `path` when a width x height x channels float image
// is over limits.max_memory (the check every read makes of the image its
// header declares, unless ReadOptions::in_bands); `what` names it in the
// message ("image", "its level 1").
void check_memory_budget(const std::string& path, uint64_t width, uint64_t height, int channels,
                         const Limits& limits, const std::string& what = "image");

// Rows per band for a caller reading `header`'s image in bands: `wanted`,
// but no more than a quarter of the memory budget holds (at least one row),
// nor than the image has.
int rows_within_budget(const Image& header, int wanted, const Limits& limits);

// Whether TextureWriter streams this output to the file as the bands come
// (EXR; KTX2, KTX and DDS in a GPU format named, but ASTC) or holds every
// level until finish() (TIFF; a GPU format chosen from the texels).
bool texture_streams(const std::string& path, const WriteOptions& opts);

// Writes a MIP-mapped texture level by level, each level in bands of rows,
// top to bottom (EXR streams them to the file as they come; TIFF collects
// them and writes at the end). The output appears, atomically, at finish().
class TextureWriter {
public:
    // `sizes`: every level's size, level 0 first (mip_sizes()). `proto`:
    // channels, names, colour space of the bands and metadata to store.
    TextureWriter(const std::string& path, const std::vector<std::pair<int, int>>& sizes,
                  const Image& proto, const WriteOptions& opts);
    ~TextureWriter();
    TextureWriter(const TextureWriter&)            = delete;
    TextureWriter& operator=(const TextureWriter&) = delete;

    // Bands must be a multiple of this many rows (but a level's last band).
    int band_height() const;
    // Rows per band of `level` (a multiple of band_height()) that make the
    // file a whole-level write makes: EXR's encoder decides per group of
    // chunks whether ZIP pays, so other bands may store chunks otherwise.
    int band_rows(int level) const;
    // Rows [y0, y0 + band.height) of `level`, in the proto's colour space;
    // converted here to the stored encoding and data type.
    void write_band(int level, int y0, const Image& band);
    // Completes the file with the average colour (in the bands' colour space,
    // stored as "oiio:AverageColor") and moves it into place.
    void finish(const std::vector<double>& average);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Writes a table whose values are not floats, as summed-area tables are:
// `data` holds proto.width*height*channels values of `type` (uint32,
// float32 or float64), interleaved, top row first. Names and metadata come
// from proto. EXR (uint32, float) or TIFF (all three); atomic like
// write_image.
void write_table(const std::string& path, const Image& proto, DataFormat type, const void* data,
                 const WriteOptions& opts);

// The same table given in bands of rows, top to bottom: an EXR's rows
// stream to the file as they come (a TIFF is written with its last band,
// bands other than one whole table gathered first). The file is
// write_table's.
class TableWriter {
public:
    // `proto`: the table's size, channels, names and metadata (no pixels).
    TableWriter(const std::string& path, const Image& proto, DataFormat type,
                const WriteOptions& opts);
    ~TableWriter();
    TableWriter(const TableWriter&)            = delete;
    TableWriter& operator=(const TableWriter&) = delete;
    // Rows per band (the last may be fewer) that make write_table's file.
    int band_rows() const;
    // Rows [y0, y0 + rows) as values of `type`, interleaved.
    void write_band(int y0, int rows, const void* data);
    // The table is complete: it appears, atomically.
    void finish();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Writes one image given in bands of rows, top to bottom, of any height:
// an EXR streams them to the file (the file write_image() makes); other
// formats gather them and are written by finish(). The output appears,
// atomically, at finish().
class ImageWriter {
public:
    // `proto`: the image's size, channels, names, colour space and
    // metadata (no pixels needed).
    ImageWriter(const std::string& path, const Image& proto, const WriteOptions& opts);
    ~ImageWriter();
    ImageWriter(const ImageWriter&)            = delete;
    ImageWriter& operator=(const ImageWriter&) = delete;
    // The next band.height rows.
    void write_rows(const Image& band);
    // Every row given: the file appears.
    void finish();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Writes a text file atomically ("-": standard output).
void write_text(const std::string& path, const std::string& text, const Notes& notes = {});

// Writes one image.
void write_image(const std::string& path, const Image& img, const WriteOptions& opts = {});

// Writes a MIP-mapped texture: levels[0] the full resolution, each next
// level smaller. The format must store MIP levels (EXR, TIFF).
void write_mipmap(const std::string& path, const std::vector<Image>& levels,
                  const WriteOptions& opts);

// The data format a write with these options will really store (after the
// format's own restrictions: EXR has no 8-bit, PNG no float ...).
DataFormat resolve_data_format(const std::string& path, const Image& img,
                               const WriteOptions& opts);

// The OIIO format name ("openexr", "tiff", ...) for a path and --format.
std::string output_format_name(const std::string& path, const std::string& format);

// Throws a usage Error unless the output format of `path` (and
// opts.format) can store opts.compression; the message lists what it can.
void check_compression(const std::string& path, const WriteOptions& opts);

// $SOURCE_DATE_EPOCH as "YYYY:MM:DD HH:MM:SS" UTC, "" when unset; a value
// that is not a whole number of seconds up to year 9999 is a usage Error.
std::string source_date();

// True if both paths name the same existing file.
bool same_file(const std::string& a, const std::string& b);

} // namespace texkit
