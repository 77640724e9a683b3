#include "texkit/app/cli.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <sstream>

#include <OpenColorIO/OpenColorABI.h> // version macros only
#include <OpenEXR/OpenEXRConfig.h>
#include <OpenImageIO/oiioversion.h> // the version macros only: no linking
#include <fcntl.h>
#include <unistd.h>

#include "texkit/core/error.h"
#include "texkit/core/parallel.h"
#include "texkit/io/color.h"
#include "texkit/io/gpu.h"
#include "texkit/texkit.h"

namespace texkit::cli {

namespace {

extern "C" void on_fatal_signal(int sig)
{
    remove_temporary_outputs();
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

// Every signal whose default ends the process: named temporaries (only
// where the filesystem has no unnamed files) are removed first. A signal
// the caller ignores (nohup's SIGHUP, a shell's SIGPIPE) stays ignored: then
// a closed pipe is an EPIPE error, exit 1. A handler installed before main
// (a sanitizer's SIGSEGV, a fuzzer's SIGALRM) is kept too.
void install_signal_handlers()
{
    for (int sig : { SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGPIPE, SIGALRM, SIGUSR1, SIGUSR2,
                     SIGXCPU, SIGXFSZ, SIGVTALRM, SIGPROF, SIGABRT, SIGSEGV, SIGBUS, SIGFPE,
                     SIGILL, SIGTRAP, SIGSYS }) {
        struct sigaction old {};
        if (sigaction(sig, nullptr, &old) != 0)
            continue;
        bool ours = !(old.sa_flags & SA_SIGINFO) && old.sa_handler == on_fatal_signal;
        bool dfl  = !(old.sa_flags & SA_SIGINFO) && old.sa_handler == SIG_DFL;
        if (!ours && !dfl)
            continue;
        struct sigaction sa {};
        sa.sa_handler = on_fatal_signal;
        sigemptyset(&sa.sa_mask);
        sigaction(sig, &sa, nullptr);
    }
}

// A closed standard descriptor would be taken by the next file opened (an
// output could land on "stdout"): hold each closed one with /dev/null,
// opened the wrong way round so that using it fails as it would have.
void hold_closed_std_descriptors()
{
    for (int fd = 0; fd <= 2; ++fd)
        if (fcntl(fd, F_GETFD) < 0 && errno == EBADF) {
            int n = open("/dev/null", fd == 0 ? O_WRONLY : O_RDONLY);
            if (n >= 0 && n != fd) {
                dup2(n, fd);
                close(n);
            }
        }
}

// Whatever went to stdout must have arrived: --help into a full disk is a
// failure.
bool stdout_ok()
{
    std::cout.flush();
    return std::fflush(stdout) == 0 && !std::ferror(stdout) && std::cout.good();
}

} // namespace

double parse_number(const std::string& option, const std::string& text, double lo, double hi,
                    bool integer)
{
    auto range = [&] {
        std::ostringstream r;
        r << (integer ? "a whole number from " : "a number from ") << lo << " to " << hi;
        return r.str();
    };
    const char* b = text.c_str();
    char* end     = nullptr;
    errno         = 0;
    double v      = std::strtod(b, &end);
    bool plain    = !text.empty() && !std::isspace(static_cast<unsigned char>(text[0]))
                 && text.find_first_of("xXpP") == std::string::npos; // no hex floats
    if (!plain || end == b || *end != '\0' || !std::isfinite(v) || errno == ERANGE
        || (integer && (v != std::floor(v) || text.find_first_of(".eE") != std::string::npos))
        || v < lo || v > hi)
        throw usage_error(option + ": '" + text + "' is not " + range());
    return v;
}

std::vector<double> parse_numbers(const std::string& option, const std::string& text,
                                  std::size_t count, double lo, double hi,
                                  const std::string& form)
{
    std::vector<double> v;
    std::size_t start = 0;
    for (;;) {
        std::size_t comma = text.find(',', start);
        std::string item =
            text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        v.push_back(parse_number(option, item, lo, hi));
        if (comma == std::string::npos)
            break;
        start = comma + 1;
    }
    if (v.size() != count)
        throw usage_error(option + " takes " + std::to_string(count) + " numbers, " + form
                          + "; got " + std::to_string(v.size()));
    return v;
}

std::pair<int, int> parse_dimensions(const std::string& option, const std::string& text,
                                     int max)
{
    auto x = text.find('x');
    if (x == std::string::npos) { // N: N x N, as the cube tools' --size
        const int n = int(parse_number(option, text, 1, max, true));
        return { n, n };
    }
    return { int(parse_number(option, text.substr(0, x), 1, max, true)),
             int(parse_number(option, text.substr(x + 1), 1, max, true)) };
}

int parse_square_size(const std::string& option, const std::string& text, int max)
{
    const auto [w, h] = parse_dimensions(option, text, max);
    if (w != h)
        throw usage_error(option + " " + text
                          + ": a cube face, a probe and a DFG table are "
                            "square; give N (or NxN)");
    return w;
}

std::string number_text(double v)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

uint64_t parse_size(const std::string& text)
{
    // Digits, an optional fraction, an optional unit: no exponents, no hex.
    std::size_t pos = 0;
    while (pos < text.size()
           && (std::isdigit(static_cast<unsigned char>(text[pos])) || text[pos] == '.'))
        ++pos;
    std::string number = text.substr(0, pos), unit = text.substr(pos);
    double scale = 1;
    if (unit == "K" || unit == "k" || unit == "KiB")
        scale = 1024.0;
    else if (unit == "M" || unit == "m" || unit == "MiB")
        scale = 1024.0 * 1024;
    else if (unit == "G" || unit == "g" || unit == "GiB")
        scale = 1024.0 * 1024 * 1024;
    else if (!unit.empty() && unit != "B")
        number.clear();
    if (number.empty() || std::count(number.begin(), number.end(), '.') > 1 || number == ".")
        throw usage_error("cannot read size '" + text + "' (e.g. 512M, 8G)");
    double bytes = std::strtod(number.c_str(), nullptr) * scale;
    if (!(bytes >= 1) || bytes > double(1ull << 60))
        throw usage_error("size '" + text + "' is out of range (1 byte to 1024P)");
    return uint64_t(bytes);
}

CLI::Validator number_in(double lo, double hi, bool integer)
{
    return CLI::Validator(
        [=](std::string& value) {
            try {
                parse_number("value", value, lo, hi, integer);
                return std::string();
            } catch (const Error& e) {
                return std::string(e.what()).substr(std::string("value: ").size());
            }
        },
        std::string()); // the option's own help states the range
}

Tool::Tool(std::string name, std::string description, int inputs)
    : name_(std::move(name)), ninputs_(inputs),
      app_(std::make_unique<CLI::App>(std::move(description), name_))
{
    CLI::App& a = *app_;
    a.set_help_flag("-h,--help", "Print this help and exit");
    a.add_flag("--version", common_.show_version,
               "Print the texkit version and the linked library versions");
    auto* in = a.add_option("input", common_.inputs,
                            inputs == 1 ? "Input image, - for standard input"
                                        : "Input images, - for standard input")
                   ->type_name("INPUT");
    if (inputs >= 0) // help then shows exactly what is taken
        in->expected(0, inputs);
    a.add_option("-o,--output", common_.output,
                 "Output file, - for standard output (EXR unless --format)")
        ->type_name("OUTPUT");
    auto* g = "Common options";
    a.add_flag("-v,--verbose", common_.verbose, "Say what is being done, on stderr")->group(g);
    a.add_flag("-q,--quiet", common_.quiet, "Print errors only")->group(g);
    a.add_option("--threads", common_.threads,
                 "Worker threads, 0 = one per core (output is the same for any value)")
        ->type_name("N")
        ->check(number_in(0, max_threads, true))
        ->group(g);
    a.add_option("--format", common_.format,
                 "Output file format (exr, tif, tx, png, jpg, hdr, ktx2, ktx, dds, ...), "
                 "default from the extension")
        ->type_name("FMT")
        ->group(g);
    a.add_option("-d,--data-format", common_.data_format,
                 "Stored data type: uint8, uint16, half or float "
                 "(default: the input's)")
        ->type_name("TYPE")
        ->group(g);
    a.add_option("--compression", common_.compression,
                 "Output compression (none, zip, piz, dwaa:45, ...; default zip "
                 "for EXR and TIFF)")
        ->type_name("NAME")
        ->group(g);
    a.add_option("--gpu-format", common_.gpu_format,
                 "GPU texel format of a .ktx2 or .dds output: bc1, bc3, bc4, bc5, "
                 "astc-6x6, rgba8, rgba16f, rgb9e5, ... (default: by what the image "
                 "holds; -v says which)")
        ->type_name("NAME")
        ->group(g);
    a.add_option("--quality", common_.quality,
                 "GPU block encoders' effort: fast, normal or best (default normal)")
        ->type_name("LEVEL")
        ->group(g);
    a.add_flag("--zstd{18}", common_.zstd,
               "A .ktx2 output's levels compressed with Zstandard (supercompression 2), "
               "--zstd=LEVEL 1 to 22 (default 18, as ktx create)")
        ->group(g);
    a.add_flag("--rdo{1}", common_.rdo,
               "UASTC blocks made to repeat their neighbours' bytes so that zstd packs "
               "them smaller, for a little error: --rdo=LAMBDA 0.1 to 10 (default 1, "
               "about 1.5 dB for a quarter off a game texture)")
        ->group(g);
    a.add_option("--colorspace", common_.colorspace,
                 "Colour space of the input, overriding its tag "
                 "(sRGB, linear, or an OCIO name)")
        ->type_name("NAME")
        ->group(g);
    a.add_flag("--data", common_.data,
               "The input's values are data (roughness, metalness, occlusion, masks, "
               "heights): read, filtered and stored as they are, never colour-converted; "
               "linear GPU formats")
        ->group(g);
    a.add_option("--colorconfig", common_.colorconfig,
                 "OpenColorIO config file (default: $OCIO, else built-in)")
        ->type_name("FILE")
        ->group(g);
    a.add_option("--fixnan", common_.fixnan,
                 "NaN/Inf input values: error (refuse), black, or box3 "
                 "(3x3 mean of finite neighbours)")
        ->type_name("POLICY")
        ->group(g);
    a.add_flag("--clamp", common_.clamp,
               "Colour below 0 read as 0 (HDRIs' small negatives; the GPU format then "
               "needs no sign)")
        ->group(g);
    a.add_option("--clamp-max", common_.clamp_max,
                 "Colour above V read as V (a sun's spike, before filtering or "
                 "convolution), e.g. 64")
        ->type_name("V")
        ->check(number_in(1e-30, 3.4e38))
        ->group(g);
    a.add_option("--max-memory", common_.max_memory,
                 "Memory budget for one image, e.g. 512M, 8G (default 8G)")
        ->type_name("SIZE")
        ->group(g);
    a.add_flag("--progress", common_.progress,
               "Show a progress bar on stderr (default when stderr is a terminal)")
        ->group(g);
    a.add_flag("--no-progress", common_.no_progress, "Never show a progress bar")->group(g);
}

Tool::~Tool() = default;

void Tool::print(const std::string& text) const
{
    // One line per message: library errors may carry their own newlines,
    // and bytes of a damaged file (printable: as \xNN, never raw).
    std::string flat;
    for (char c : spell_options(text))
        if (c == '\n')
            flat += "; ";
        else
            flat += c;
    while (flat.size() >= 2 && flat.compare(flat.size() - 2, 2, "; ") == 0)
        flat.resize(flat.size() - 2);
    std::string line = name_ + ": " + printable(flat) + "\n";
    if (bar_open_) { // a message under a half-drawn bar starts a line of its own
        line      = "\n" + line;
        bar_open_ = false;
    }
    std::fwrite(line.data(), 1, line.size(), stderr);
}
void Tool::note(const std::string& text) const
{
    if (common_.verbose && !common_.quiet)
        print(text);
}
Notes Tool::notes() const
{
    if (!common_.verbose || common_.quiet)
        return {};
    return [this](const std::string& text) { print(text); };
}
void Tool::warn(const std::string& text) const
{
    if (!common_.quiet)
        print("warning: " + text);
}

void Tool::validate()
{
    const CommonOptions& c = common_;
    bool no_input_ok       = input_optional_ && input_optional_() && c.inputs.empty();
    if (ninputs_ >= 0 && int(c.inputs.size()) != ninputs_ && !no_input_ok)
        throw usage_error(c.inputs.empty()
                              ? std::string("missing input file")
                              : "expected " + std::to_string(ninputs_) + " input, got "
                                    + std::to_string(c.inputs.size()));
    if (ninputs_ < 0 && c.inputs.empty() && !no_input_ok)
        throw usage_error("missing input file");
    if (c.output.empty() && !(output_optional_ && *output_optional_))
        throw usage_error("missing -o OUTPUT");
    for (const auto& in : c.inputs)
        if (in == c.output && in != "-")
            throw usage_error("output '" + c.output + "' is the input; it would destroy it");
        else if (same_file(in, c.output))
            throw usage_error("output '" + c.output + "' is the same file as input '" + in
                              + "'; it would destroy it");
    if (!c.max_memory.empty())
        limits_.max_memory = parse_size(c.max_memory);
    source_date(); // a bad SOURCE_DATE_EPOCH fails here, before any work
    if (!c.output.empty() && !c.compression.empty() && !asset_output_) {
        WriteOptions w;
        w.format      = c.format;
        w.compression = c.compression;
        if (c.output != "-" || !c.format.empty())
            check_compression(c.output, w);
    }
    if (!c.colorconfig.empty())
        note_input_file(c.colorconfig);
    parse_named(fixnan_names, c.fixnan, "--fixnan");
    if (!c.data_format.empty())
        parse_named(data_format_names, c.data_format, "--data-format");
    if (!c.format.empty() && !asset_output_)
        output_format_name("", c.format);
    parse_named(gpu_quality_names, c.quality, "--quality");
    if (c.zstd != 0) {
        if (c.zstd < 1 || c.zstd > 22)
            throw usage_error("--zstd takes a level from 1 to 22 (--zstd=19)");
        const bool ktx2 =
            asset_output_ // (an asset tool has its own rule)
            || (c.output == "-"
                    ? c.format == "ktx2"
                    : c.output.empty() || output_format_name(c.output, c.format) == "ktx2");
        if (!ktx2)
            throw usage_error("--zstd is KTX2's supercompression; '" + c.output
                              + "' is not a .ktx2 (or --format ktx2)");
    }
    if (!c.rdo.empty()) {
        rdo_lambda_ = float(parse_number("--rdo", c.rdo, 0.1, 10, false));
        if (!asset_output_
            && (c.gpu_format.empty() || gpu_format(c.gpu_format).codec != GpuCodec::uastc))
            throw usage_error(
                "--rdo is for UASTC blocks: add --gpu-format uastc, uastc-srgb or "
                "uastc-normal (and --zstd, which it makes smaller)");
    }
    if (!c.gpu_format.empty() && !asset_output_) {
        gpu_format(c.gpu_format);
        if (c.output == "-" && c.format.empty())
            throw usage_error("--gpu-format with -o - needs --format ktx2 or --format dds "
                              "(standard output is EXR otherwise)");
        if (!c.output.empty() && !is_gpu_container(c.output, c.format))
            throw usage_error("--gpu-format is for .ktx2 and .dds outputs (or --format "
                              "ktx2|dds); '"
                              + c.output + "' is " + output_format_name(c.output, c.format));
    }
    if (!c.colorconfig.empty() && access(c.colorconfig.c_str(), R_OK) != 0)
        throw usage_error("cannot read --colorconfig '" + c.colorconfig + "'");
    set_threads(c.threads);
    set_color_config(c.colorconfig);
    progress_enabled_ = !c.no_progress && !c.quiet && (c.progress || isatty(2));
}

ReadOptions Tool::read_options(bool data_image) const
{
    ReadOptions r;
    r.limits         = limits_;
    r.data           = data_image || common_.data;
    r.colorspace     = common_.colorspace;
    r.fixnan         = parse_named(fixnan_names, common_.fixnan, "--fixnan");
    r.clamp_negative = common_.clamp;
    r.clamp_max      = common_.clamp_max;
    r.notes          = notes();
    return r;
}

WriteOptions Tool::write_options() const
{
    WriteOptions w;
    w.format      = common_.format;
    w.compression = common_.compression;
    w.gpu_format  = common_.gpu_format;
    w.gpu_quality = parse_named(gpu_quality_names, common_.quality, "--quality");
    w.zstd_level  = common_.zstd;
    w.uastc_rdo   = rdo_lambda_;
    if (!common_.data_format.empty())
        w.data_format = parse_named(data_format_names, common_.data_format, "--data-format");
    w.software = software_;
    w.notes    = notes();
    return w;
}

Progress Tool::progress()
{
    if (!progress_enabled_)
        return {};
    // The bar never goes back: phases that report over the same span (two
    // files read with the same options) cannot make it jump.
    return [this](double f) {
        int pct = int(std::clamp(f, 0.0, 1.0) * 100.0 + 0.5);
        if (pct <= progress_drawn_)
            return;
        progress_drawn_ = pct;
        bar_open_       = pct < 100;
        int filled      = pct * 30 / 100;
        std::string bar = "\r" + name_ + ": [" + std::string(filled, '#')
                          + std::string(30 - filled, ' ') + "] " + std::to_string(pct) + "%";
        if (pct >= 100)
            bar += "\n";
        std::fwrite(bar.data(), 1, bar.size(), stderr);
        std::fflush(stderr);
    };
}

namespace {

// Edit distance of two short strings (option names).
std::size_t edit_distance(const std::string& a, const std::string& b)
{
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j)
        row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0]           = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({ row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1]) });
            diag   = up;
        }
    }
    return row[b.size()];
}

// Lower case without '-' and '_': "--fix-nan" and "--fixnan" compare equal.
std::string folded(const std::string& s)
{
    std::string f;
    for (char c : s)
        if (c != '-' && c != '_')
            f += char(std::tolower(static_cast<unsigned char>(c)));
    return f;
}

} // namespace

// The first long option on the command line this tool does not have, as a
// usage error naming it and the nearest one it has. CLI11 would take an
// unknown option's value for a second input ("At Most 1 required").
void Tool::check_option_names(int argc, char** argv) const
{
    std::vector<std::string> names;
    for (const CLI::Option* o : app_->get_options())
        for (const std::string& n : o->get_lnames())
            names.push_back(n);
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--")
            return; // the rest are inputs
        if (a.size() < 3 || a.compare(0, 2, "--") != 0)
            continue;
        const std::string name = a.substr(2, a.find('=') - 2);
        if (std::find(names.begin(), names.end(), name) != names.end())
            continue;
        std::string best;
        std::size_t best_d = 4; // suggest only what is this close
        for (const std::string& n : names) {
            const std::size_t d =
                folded(n) == folded(name) ? 0 : edit_distance(folded(n), folded(name));
            if (d < best_d) {
                best_d = d;
                best   = n;
            }
        }
        throw usage_error("unknown option --" + printable(name)
                          + (best.empty() ? "" : " (did you mean --" + best + "?)"));
    }
}

int Tool::run(int argc, char** argv, const std::function<void()>& body)
{
    install_signal_handlers();
    hold_closed_std_descriptors();
    if (argc <= 1) {
        std::string u = "usage: " + name_ + " [options] INPUT -o OUTPUT\n" + "Try '" + name_
                        + " --help' for more information.\n";
        std::fwrite(u.data(), 1, u.size(), stderr);
        return usage;
    }
    auto finished = [&](int code) {
        if (!stdout_ok()) {
            print(std::string("cannot write standard output: ") + std::strerror(errno));
            return int(failure);
        }
        return code;
    };
    try {
        check_option_names(argc, argv);
        app_->parse(argc, argv);
    } catch (const Error& e) {
        print(e.what());
        print("try '" + name_ + " --help' for more information");
        return usage;
    } catch (const CLI::CallForHelp&) {
        std::cout << app_->help();
        return finished(success);
    } catch (const CLI::ParseError& e) {
        print(e.what());
        print("try '" + name_ + " --help' for more information");
        return usage;
    }
    if (common_.show_version) {
        std::cout << name_ << " (texkit) " << version() << "\n"
                  << "OpenImageIO " << OIIO_VERSION_MAJOR << "." << OIIO_VERSION_MINOR << "."
                  << OIIO_VERSION_PATCH << ", OpenEXR " << OPENEXR_VERSION_STRING
                  << ", OpenColorIO " << OCIO_VERSION << "\n";
        return finished(success);
    }
    // Provenance without absolute paths: file arguments keep their base name.
    // Options that cannot change the output are left out, so the bytes do not
    // depend on them either.
    software_ = "texkit " + std::string(version()) + " " + name_;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--threads" && i + 1 < argc) {
            ++i;
            continue;
        }
        if (a.rfind("--threads=", 0) == 0 || a == "-v" || a == "--verbose" || a == "-q"
            || a == "--quiet" || a == "--progress" || a == "--no-progress")
            continue;
        software_ += " " + base_name(a);
    }

    try {
        // Every output of the run appears at the end, together, or none.
        OutputGroup outputs;
        validate();
        body();
        if (!stdout_ok())
            throw Error("-",
                        std::string("cannot write standard output: ") + std::strerror(errno));
        outputs.publish();
        return success;
    } catch (const Error& e) {
        std::string where = e.file().empty() ? "" : e.file() + ": ";
        print(where + e.what());
        if (e.kind() == Error::Kind::usage) {
            print("try '" + name_ + " --help' for more information");
            return usage;
        }
        return failure;
    } catch (const std::bad_alloc&) {
        print("out of memory");
        return failure;
    } catch (const std::exception& e) {
        print(e.what());
        return failure;
    }
}

Wrap2D WrapOptions::resolve(Wrap fallback) const
{
    Wrap b = both.empty() ? fallback : parse_named(wrap_names, both, "--wrap");
    return { s.empty() ? b : parse_named(wrap_names, s, "--swrap"),
             t.empty() ? b : parse_named(wrap_names, t, "--twrap") };
}

void add_wrap_options(CLI::App& app, WrapOptions& w, const std::string& help)
{
    app.add_option("--wrap", w.both, help + " (repeat: periodic, as OIIO names it)")
        ->type_name("MODE")
        ->capture_default_str();
    app.add_option("--swrap", w.s, "Wrap mode along s (x), overrides --wrap")
        ->type_name("MODE");
    app.add_option("--twrap", w.t, "Wrap mode along t (y), overrides --wrap")
        ->type_name("MODE");
}

} // namespace texkit::cli
