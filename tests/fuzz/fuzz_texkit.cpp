// libFuzzer target over texkit's own parsing and validation: the first
// byte picks what the rest is fed to. Every input must end in a result or
// a texkit::Error, never a crash, a sanitizer report, a hang or an abort.
//   cmake -S . -B build-fuzz -DTEXKIT_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++
//   build-fuzz/bin/texkit_fuzz -max_total_time=60 CORPUS_DIR
#include <cstdint>
#include <string>
#include <vector>

#include "texkit/algo/env/envmap.h"
#include "texkit/algo/filter/texfilter.h"
#include "texkit/algo/ibl/irradiance.h"
#include "texkit/algo/mip/pyramid.h"
#include "texkit/app/cli.h"
#include "texkit/app/mkmip.h"
#include "texkit/core/error.h"
#include "texkit/core/image.h"
#include "texkit/core/wrap.h"
#include "texkit/io/io.h"

#include "exr/exr_header.h"
#include "exr/exr_io.h"
#include "sniff.h"
#include "targa/tga_io.h"
#include "tiff/tiff_read.h"

namespace {

texkit::Limits small_limits()
{
    texkit::Limits l; // keep each run small: a fuzzer's input claims anything
    l.max_dimension = 4096;
    l.max_memory    = 64ull << 20;
    return l;
}

// Whole-file reads from memory: texkit's EXR header pre-check, then OpenEXR
// (EXR only: other formats need the OpenImageIO module, which the fuzz
// build does not load).
void read_exr(const std::vector<unsigned char>& bytes)
{
    if (bytes.size() < 4 || bytes[0] != 0x76 || bytes[1] != 0x2f || bytes[2] != 0x31
        || bytes[3] != 0x01)
        return;
    texkit::ReadOptions o;
    o.limits          = small_limits();
    o.fixnan          = texkit::FixNan::black;
    texkit::Image img = texkit::read_image_from_memory(bytes, "fuzz.exr", o);
    // Layout detection on what was read, as the environment tools do.
    texkit::env::detect_layout(img, texkit::env::Layout::automatic, "fuzz.exr");
}

void precheck(const std::vector<unsigned char>& bytes)
{
    texkit::detail::exr_precheck(bytes, bytes.size(), small_limits(), "fuzz.exr");
}

// An image header of the fuzzed size and envmap tag through layout
// detection and the layout size rules.
void layouts(const unsigned char* d, std::size_t n)
{
    if (n < 9)
        return;
    texkit::Image h;
    h.width    = int(d[0] | d[1] << 8 | (d[2] & 0x7f) << 16);
    h.height   = int(d[3] | d[4] << 8 | (d[5] & 0x7f) << 16);
    h.channels = 3;
    if (d[6] & 1)
        h.metadata.ints["envmap"] = d[7] % 3;
    texkit::env::Layout forced = texkit::env::Layout(d[8] % 10);
    texkit::env::layout_size_problem(forced, h.width, h.height);
    texkit::env::detect_layout(h, forced, "fuzz.exr");
}

// The option parsers every tool uses, and one tool's whole command line.
void options(const std::string& text)
{
    std::vector<std::string> words;
    std::string w;
    for (char c : text) {
        if (c == '\0' || c == '\n') {
            words.push_back(w);
            w.clear();
        } else {
            w += c;
        }
    }
    words.push_back(w);
    for (const std::string& s : words) {
        auto quietly = [](auto fn) {
            try {
                fn();
            } catch (const texkit::Error&) {
            }
        };
        quietly([&] { texkit::cli::parse_size(s); });
        quietly([&] { texkit::parse_named(texkit::wrap_names, s, "wrap mode"); });
        quietly([&] { texkit::parse_named(texkit::filter_names, s, "filter"); });
        quietly([&] { texkit::parse_named(texkit::data_format_names, s, "data format"); });
        quietly([&] { texkit::parse_named(texkit::env::layout_names, s, "layout"); });
        quietly([&] { texkit::parse_named(texkit::tf::filter_kind_names, s, "filter"); });
        quietly([&] {
            texkit::parse_named(texkit::tf::lod_convention_names, s, "LOD convention");
        });
    }
    // The shared command line: parsing and validation only (the body does
    // nothing), with no file arguments that exist.
    std::vector<std::string> args = { "fuzz" };
    for (const std::string& s : words)
        if (s.size() < 64)
            args.push_back(s);
    std::vector<char*> argv;
    for (std::string& a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    texkit::cli::Tool tool("fuzz", "fuzz target");
    int sink = 0;
    tool.app().add_option("--number", sink, "a number");
    tool.run(int(args.size()), argv.data(), [] {});
}

// The number, list and size readers, and the name patterns, on every
// word: each must give a value in range or a usage Error.
void numbers(const std::string& text)
{
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find('\n', start);
        std::string s   = text.substr(start, end == std::string::npos ? end : end - start);
        start           = end == std::string::npos ? text.size() + 1 : end + 1;
        auto quietly    = [](auto fn) {
            try {
                fn();
            } catch (const texkit::Error&) {
            }
        };
        quietly([&] {
            double v = texkit::cli::parse_number("--n", s, -1e6, 1e6);
            if (!(v >= -1e6 && v <= 1e6))
                __builtin_trap();
        });
        quietly([&] { texkit::cli::parse_number("--i", s, 0, 1024, true); });
        quietly([&] { texkit::cli::parse_numbers("--quad", s, 8, -1e9, 1e9, "X0,...,Y3"); });
        quietly([&] { texkit::cli::parse_numbers("--view", s, 3, -1e6, 1e6, "X,Y,Z"); });
        quietly([&] {
            auto wh = texkit::cli::parse_dimensions("--size", s);
            if (wh.first < 1 || wh.second < 1 || wh.first > 65536 || wh.second > 65536)
                __builtin_trap();
        });
        quietly([&] {
            if (texkit::cli::parse_size(s) < 1)
                __builtin_trap();
        });
        if (s.size() < 256)
            for (int level : { 0, 7, 16 })
                texkit::level_file_name(s, level);
    }
}

// PNG through texkit's own reader (libpng with texkit's chunk check), and
// the TIFF and JPEG structure checks that run before OpenImageIO's readers.
void read_png(const std::vector<unsigned char>& bytes)
{
    if (bytes.size() < 8 || bytes[0] != 0x89 || bytes[1] != 'P')
        return;
    texkit::ReadOptions o;
    o.limits = small_limits();
    texkit::read_image_from_memory(bytes, "fuzz.png", o);
}

// JPEG through texkit's own reader (libjpeg, its warnings as errors); a
// CMYK file asks for OpenImageIO's module, which is an Error here.
void read_jpeg(const std::vector<unsigned char>& bytes)
{
    if (bytes.size() < 3 || bytes[0] != 0xFF || bytes[1] != 0xD8)
        return;
    texkit::ReadOptions o;
    o.limits = small_limits();
    texkit::read_image_from_memory(bytes, "fuzz.jpg", o);
}

// A codec reader's texels, for images up to a megatexel (null: nothing).
void read_small(texkit::codec::Reader* reader)
{
    if (!reader)
        return;
    const auto& h = reader->header();
    if (std::size_t(h.width) * std::size_t(h.height) > (1u << 20))
        return;
    std::vector<float> texels(std::size_t(h.width) * std::size_t(h.height)
                              * std::size_t(h.channels));
    reader->read(texels.data());
}

// TIFF's directory chain walked in memory, as for a file.
int tiff_directories_in(const std::vector<unsigned char>& bytes)
{
    return texkit::detail::tiff_directories(
        [&](uint64_t at, unsigned char* out, std::size_t n) {
            if (at > bytes.size() || n > bytes.size() - at)
                return false;
            std::copy(bytes.begin() + std::ptrdiff_t(at),
                      bytes.begin() + std::ptrdiff_t(at + n), out);
            return true;
        },
        bytes.size());
}

// Targa through texkit's own reader (it has no magic number: the bytes go
// straight to it), up to a megatexel.
void read_tga(const std::vector<unsigned char>& bytes)
{
    read_small(texkit::detail::open_tga("fuzz.tga", bytes).get());
}

// TIFF through texkit's own reader (libtiff, allocations bounded by the
// limits; the directory-chain check first, as for a file), up to a
// megatexel; a TIFF left to OpenImageIO is passed over.
void read_tiff(const std::vector<unsigned char>& bytes)
{
    if (bytes.size() < 8 || (bytes[0] != 'I' && bytes[0] != 'M'))
        return;
    const int dirs = tiff_directories_in(bytes);
    if (dirs < 0 || dirs > texkit::detail::max_tiff_directories)
        return;
    read_small(texkit::detail::open_tiff("fuzz.tif", &bytes, small_limits()).get());
}

void structure(const std::vector<unsigned char>& bytes)
{
    texkit::detail::jpeg_scans(bytes);
    tiff_directories_in(bytes);
}

// DDS and KTX2 through texkit's own reader (header checks, then every
// decoder on level 0).
void read_gpu(const std::vector<unsigned char>& bytes)
{
    if (bytes.size() < 4 || (bytes[0] != 'D' && bytes[0] != 0xAB))
        return;
    texkit::ReadOptions o;
    o.limits = small_limits();
    o.data   = true;
    texkit::read_image_from_memory(bytes, "fuzz.dds", o);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size)
{
    if (size < 1)
        return 0;
    const unsigned char* d = data + 1;
    std::size_t n          = size - 1;
    std::vector<unsigned char> bytes(d, d + n);
    try {
        switch (data[0] % 12) {
        case 0: read_exr(bytes); break;
        case 1: precheck(bytes); break;
        case 2: layouts(d, n); break;
        case 3:
            texkit::env::parse_sh(std::string(bytes.begin(), bytes.end()), "fuzz.sh");
            break;
        case 4: options(std::string(bytes.begin(), bytes.end())); break;
        case 5: numbers(std::string(bytes.begin(), bytes.end())); break;
        case 6: read_png(bytes); break;
        case 7: structure(bytes); break;
        case 8: read_gpu(bytes); break;
        case 9: read_jpeg(bytes); break;
        case 10: read_tga(bytes); break;
        case 11: read_tiff(bytes); break;
        }
    } catch (const texkit::Error&) {
        // A clear refusal is the expected answer to most inputs.
    }
    return 0;
}
