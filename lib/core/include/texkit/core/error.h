// The one error mechanism of the texkit library: throw texkit::Error.
#pragma once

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

} // namespace texkit
