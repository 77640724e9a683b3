// The one error mechanism of the texkit library: throw texkit::Error.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace texkit {

class Error : public std::runtime_error {
public:
    enum class Kind {
        runtime, // bad input data, I/O failure: the tools exit 1
        usage,   // an option or argument that cannot work: the tools exit 2
    };

    // `file` is the file the message concerns ("" if none; "-" for stdin or
    // stdout). The message says what is wrong, in words a user can act on.
    Error(std::string file, const std::string& message, Kind kind = Kind::runtime)
        : std::runtime_error(message), file_(std::move(file)), kind_(kind)
    {}

    const std::string& file() const { return file_; }
    Kind kind() const { return kind_; }

private:
    std::string file_;
    Kind kind_;
};

// A parameter named in a message, as the front end spells it: the library
// knows its parameters, not the command line, so it writes option("fixnan")
// and the CLI shows "--fixnan" (cli::Tool::print). Elsewhere the marker
// reads "{opt:fixnan}".
inline std::string option(const std::string& name)
{
    return "{opt:" + name + "}";
}

// The message with each option marker spelled `prefix` + name ("--fixnan").
inline std::string spell_options(std::string text, const std::string& prefix = "--")
{
    for (std::size_t at; (at = text.find("{opt:")) != std::string::npos;) {
        std::size_t end = text.find('}', at);
        if (end == std::string::npos)
            break;
        text = text.substr(0, at) + prefix + text.substr(at + 5, end - at - 5)
               + text.substr(end + 1);
    }
    return text;
}

// Shorthand for an error about an option value (exit 2).
inline Error usage_error(const std::string& message)
{
    return Error("", message, Error::Kind::usage);
}

// A string from a file, safe to print: control bytes, DEL and bytes that
// are not UTF-8 become \xNN, so an attribute cannot drive the terminal.
inline std::string printable(const std::string& s)
{
    static const char hex[] = "0123456789abcdef";
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const unsigned char c = static_cast<unsigned char>(s[i]);
        std::size_t n         = c < 0x80         ? 0
                                : (c >> 5) == 6  ? 1
                                : (c >> 4) == 14 ? 2
                                : (c >> 3) == 30 ? 3
                                                 : 4;
        bool ok               = n < 4; // a lead byte, then n continuation bytes
        for (std::size_t k = 1; ok && k <= n; ++k)
            ok = i + k < s.size() && (static_cast<unsigned char>(s[i + k]) >> 6) == 2;
        if (c >= 0x20 && c != 0x7f && ok && (n == 0 || c >= 0xC2)) {
            out.append(s, i, n + 1);
            i += n;
            continue;
        }
        out += "\\x";
        out += hex[c >> 4];
        out += hex[c & 15];
    }
    return out;
}

// A size in bytes for messages: whole bytes under 1 MiB (where whole MiB
// printed a need and a budget both as 0), else MiB to a tenth.
inline std::string byte_size_text(uint64_t bytes)
{
    if (bytes < (1u << 20))
        return std::to_string(bytes) + " bytes";
    const uint64_t tenths = (bytes * 10 + (1u << 19)) >> 20;
    return std::to_string(tenths / 10) + "." + std::to_string(tenths % 10) + " MiB";
}

} // namespace texkit
