// The command line every texkit tool shares: common options, messages,
// exit codes, signal handling. A tool's main declares its own options on
// app(), then calls run() with the body that does the work.
//
//   TOOL [options] INPUT... -o OUTPUT
//
// Exit codes: 0 success, 1 runtime failure (bad input, I/O), 2 usage error.
// Every message goes to stderr and starts with "TOOL: "; stdout carries
// image data only (with -o -), and nothing at all on failure.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "texkit/core/progress.h"
#include "texkit/core/wrap.h"
#include "texkit/io/io.h"

namespace texkit::cli {

enum Exit { success = 0, failure = 1, usage = 2 };

// The options every tool has, as parsed.
struct CommonOptions {
    std::vector<std::string> inputs;
    std::string output;
    bool verbose = false;
    bool quiet   = false;
    int threads  = 0;
    std::string format;
    std::string data_format;
    std::string compression;
    std::string gpu_format;
    std::string quality = "normal";
    int zstd            = 0; // --zstd[=LEVEL]: KTX2 zstd supercompression (0 = none)
    std::string rdo;         // --rdo[=LAMBDA]: UASTC rate-distortion for zstd ("" = none)
    std::string colorspace;
    std::string colorconfig;
    bool data          = false; // --data: the values are data, never colour-converted
    std::string fixnan = "error";
    bool clamp         = false; // --clamp: negative colour to 0
    double clamp_max   = 0;     // --clamp-max V: colour above V to V (0 = none)
    std::string max_memory;
    bool progress     = false;
    bool no_progress  = false;
    bool show_version = false;
};

class Tool {
public:
    // `inputs`: how many positional inputs the tool takes (-1: one or more).
    Tool(std::string name, std::string description, int inputs = 1);
    ~Tool();

    CLI::App& app() { return *app_; }
    const CommonOptions& common() const { return common_; }
    const std::string& name() const { return name_; }

    // Parses argv and runs body; returns the process exit code. Errors thrown
    // by body (texkit::Error, std::exception) become messages here.
    int run(int argc, char** argv, const std::function<void()>& body);
    void check_option_names(int argc, char** argv) const;

    // Options translated for the library (valid inside body).
    ReadOptions read_options(bool data_image) const;
    WriteOptions write_options() const;
    const std::string& input(std::size_t i = 0) const { return common_.inputs.at(i); }
    const std::string& output() const { return common_.output; }

    // -o may be left out when *flag is true after parsing (report modes).
    void output_optional_when(const bool* flag) { output_optional_ = flag; }
    // The input may be left out when pred() is true after parsing.
    void input_optional_when(std::function<bool()> pred) { input_optional_ = std::move(pred); }

    // The output is not an image (gltf2ktx2's glTF): --format, --zstd,
    // --gpu-format and --compression are then the tool's to check.
    void output_is_not_an_image() { asset_output_ = true; }

    // A progress callback drawing a bar on stderr (empty when disabled).
    Progress progress();

    // Messages on stderr: "TOOL: text". note() only with --verbose; warn()
    // unless --quiet.
    void note(const std::string& text) const;
    Notes notes() const; // note() for the library (empty unless --verbose)
    void warn(const std::string& text) const;
    void print(const std::string& text) const; // always

private:
    std::string name_;
    int ninputs_;
    std::unique_ptr<CLI::App> app_;
    CommonOptions common_;
    Limits limits_;
    std::string software_;
    bool progress_enabled_       = false;
    int progress_drawn_          = -1;
    mutable bool bar_open_       = false; // a bar is drawn and not finished
    const bool* output_optional_ = nullptr;
    bool asset_output_           = false;
    float rdo_lambda_            = 0; // --rdo's, as validate read it
    std::function<bool()> input_optional_;

    void validate();
};

// The one reader of numbers on the command line: the whole text must be a
// finite number in [lo, hi] (a whole number with `integer`); anything else
// (NaN, infinities, trailing characters, out of range) is a usage Error
// naming `option` and the range.
double parse_number(const std::string& option, const std::string& text, double lo, double hi,
                    bool integer = false);
// "A,B,C": exactly `count` numbers, each as parse_number reads it; `form`
// names them in the message ("X,Y,Z").
std::vector<double> parse_numbers(const std::string& option, const std::string& text,
                                  std::size_t count, double lo, double hi,
                                  const std::string& form);
// "WxH", each a whole number from 1 to `max`, or "N" for N x N: --size in
// every tool.
std::pair<int, int> parse_dimensions(const std::string& option, const std::string& text,
                                     int max = 65536);
// The same for what must be square (cube faces): "N" or "NxN".
int parse_square_size(const std::string& option, const std::string& text, int max);
// A number as a person writes it ("%g": 0.5, 1e+06), for messages.
std::string number_text(double v);
// "8G", "512M", "64K", "1000" (bytes) -> bytes, 1 byte to 2^60; throws a
// usage Error.
uint64_t parse_size(const std::string& text);

// A CLI11 check that the option's value(s) are numbers as parse_number
// reads them: app.add_option(...)->check(number_in(0, 1)).
CLI::Validator number_in(double lo, double hi, bool integer = false);

// The most worker threads --threads takes.
constexpr int max_threads = 1024;

// --wrap MODE (both axes) with --swrap/--twrap overriding one axis, as the
// tools that sample outside the image declare them.
struct WrapOptions {
    std::string both, s, t;
    // The modes asked for, `fallback` where none was (throws a usage Error).
    Wrap2D resolve(Wrap fallback) const;
};
// `help` describes --wrap (and shows its default, if w.both has one).
void add_wrap_options(CLI::App& app, WrapOptions& w, const std::string& help);

} // namespace texkit::cli
