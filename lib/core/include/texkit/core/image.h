// texkit::Image, the value type every algorithm takes and returns.
//
// Ownership and copying: an Image owns its pixels (a std::vector of floats).
// Copying an Image copies every pixel; moving it is cheap. There is no
// sharing and no reference counting, so two Images never alias.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "texkit/core/names.h"

namespace texkit {

// The allocator of pixel buffers. Growing a vector does not zero the new
// floats (a reader or filter writes every one of them, often from several
// threads, which then also share the page faults), and buffers of 1 MiB and
// more are whole transparent huge pages, which makes first touch of a
// large image about 500 times cheaper in page faults.
// Memory for large buffers, not zeroed: from 1 MiB up, whole transparent
// huge pages (huge_pages.cpp, which says why); freed by std::free.
void* allocate_large(std::size_t bytes);

template <class T> struct PixelAllocator {
    using value_type = T;
    PixelAllocator() = default;
    template <class U> PixelAllocator(const PixelAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) { return static_cast<T*>(allocate_large(n * sizeof(T))); }
    void deallocate(T* p, std::size_t) noexcept { std::free(p); }
    template <class U> void construct(U* p) noexcept { ::new (static_cast<void*>(p)) U; }
    template <class U, class... A> void construct(U* p, A&&... a)
    {
        ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }
    template <class U> bool operator==(const PixelAllocator<U>&) const { return true; }
    template <class U> bool operator!=(const PixelAllocator<U>&) const { return false; }
};
using PixelVector = std::vector<float, PixelAllocator<float>>;
// Any large array filled by its producer (tables, scratch buffers).
template <class T> using LargeVector = std::vector<T, PixelAllocator<T>>;

// How pixel values are (or will be) stored in a file. In memory they are
// always float; integer formats hold code values normalised to [0, 1].
enum class DataFormat {
    unknown, // not known / not chosen: "use the default"
    uint8,   // 8-bit unsigned normalised
    uint16,  // 16-bit unsigned normalised
    uint32,  // 32-bit unsigned integer code values (summed-area tables)
    int8,    // 8-bit signed normalised, [-1, 1] (TIFF only: snorm normals)
    int16,   // 16-bit signed normalised, [-1, 1] (TIFF only)
    half,    // 16-bit float
    float32, // 32-bit float
    float64, // 64-bit float (TIFF only)
};

// The names -d accepts.
inline constexpr Named<DataFormat> data_format_names[] = {
    { "uint8", DataFormat::uint8 },   { "uint16", DataFormat::uint16 },
    { "uint32", DataFormat::uint32 }, { "int8", DataFormat::int8 },
    { "int16", DataFormat::int16 },   { "half", DataFormat::half },
    { "float", DataFormat::float32 }, { "double", DataFormat::float64 },
};
bool is_integer(DataFormat f);

// Extra file attributes carried through the library; plain values only,
// written to the output file under their names.
struct Metadata {
    std::map<std::string, std::string> strings;
    std::map<std::string, int> ints;
    std::map<std::string, std::vector<float>> floats; // float or float array
};

struct Image {
    int width    = 0;
    int height   = 0;
    int channels = 0;
    PixelVector pixels;                     // width*height*channels floats
    std::vector<std::string> channel_names; // one per channel: "R", "G", ...
    int alpha_channel = -1;                 // index of alpha, -1 if none
    // The colour encoding the pixels are in: "linear" or "sRGB" for the
    // built-in encodings, else an OpenColorIO colour-space name.
    std::string colorspace = "linear";
    // The encoding the file stored them in, before any conversion on read.
    std::string source_colorspace = "linear";
    // How the pixels were stored in the file they came from.
    DataFormat source_format = DataFormat::unknown;
    Metadata metadata;
    // String attributes of the file it was read from that texkit acts on
    // (wrapmodes; texkit:convention, the cube face frame): defaults for
    // options not given. Never written to an output.
    std::map<std::string, std::string> source_attributes;

    Image() = default;
    // A width x height x channels image of zeros, channels named R,G,B,A
    // (or Y for one channel), alpha set for 2 and 4 channels.
    Image(int width, int height, int channels);

    std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
    std::size_t value_count() const { return pixel_count() * channels; }
    bool empty() const { return pixels.empty(); }

    float* row(int y) { return pixels.data() + std::size_t(y) * width * channels; }
    const float* row(int y) const { return pixels.data() + std::size_t(y) * width * channels; }
    float* at(int x, int y) { return row(y) + std::size_t(x) * channels; }
    const float* at(int x, int y) const { return row(y) + std::size_t(x) * channels; }
};

// Default channel names for n channels: Y, YA, RGB, RGBA, then RGBA + c4...
std::vector<std::string> default_channel_names(int channels);

// A width x height x channels image whose pixels are left uninitialised,
// for a caller that writes every one (saves zeroing and a second touch of
// every page of a large image).
Image image_for_writing(int width, int height, int channels);

// Copies everything but the pixels (sizes, names, colour space, metadata),
// with a new size and a zeroed pixel buffer (zeroed in parallel).
Image like(const Image& proto, int width, int height);
// The same with the pixels left uninitialised, for a caller that writes
// every one of them.
Image like_for_writing(const Image& proto, int width, int height);

} // namespace texkit
