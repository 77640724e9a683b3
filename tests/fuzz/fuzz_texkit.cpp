// libFuzzer target over texkit's own parsing and validation: the first
// byte picks what the rest is fed to. Every input must end in a result or
// a texkit::Error, never a crash, a sanitizer report, a hang or an abort.
//   cmake -S . -B build-fuzz -DTEXKIT_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++
//   build-fuzz/bin/texkit_fuzz -max_total_time=60 CORPUS_DIR
#include <cstdint>
#include <string>
#include <vector>

#include "../../lib/src/exr_io.h"
#include "texkit/cli.h"
#include "texkit/envmap.h"
#include "texkit/error.h"
#include "texkit/image.h"
#include "texkit/io.h"
#include "texkit/irradiance.h"
#include "texkit/pyramid.h"
#include "texkit/texfilter.h"
#include "texkit/wrap.h"

namespace {

texkit::Limits small_limits()
{
    texkit::Limits l;  // keep each run small: a fuzzer's input claims anything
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
    o.limits = small_limits();
    o.fixnan = texkit::FixNan::black;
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
        quietly([&] { texkit::parse_wrap(s); });
        quietly([&] { texkit::parse_filter(s); });
        quietly([&] { texkit::parse_data_format(s); });
        quietly([&] { texkit::env::parse_layout(s); });
        quietly([&] { texkit::tf::parse_filter_kind(s); });
        quietly([&] { texkit::tf::parse_lod_convention(s); });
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

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size)
{
    if (size < 1)
        return 0;
    const unsigned char* d = data + 1;
    std::size_t n          = size - 1;
    std::vector<unsigned char> bytes(d, d + n);
    try {
        switch (data[0] % 5) {
        case 0: read_exr(bytes); break;
        case 1: precheck(bytes); break;
        case 2: layouts(d, n); break;
        case 3: texkit::env::parse_sh(std::string(bytes.begin(), bytes.end()), "fuzz.sh"); break;
        case 4: options(std::string(bytes.begin(), bytes.end())); break;
        }
    } catch (const texkit::Error&) {
        // A clear refusal is the expected answer to most inputs.
    }
    return 0;
}
