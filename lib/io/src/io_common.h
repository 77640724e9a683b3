// What io's reading and writing share: errno's text, the -v notes on
// what is read and written, and the wrapper that turns library and system
// exceptions into texkit Errors about a file.
#pragma once

#include <cerrno>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>

#include "texkit/core/error.h"
#include "texkit/core/image.h"
#include "texkit/io/options.h"

namespace texkit::detail {

inline std::string errno_text()
{
    return std::strerror(errno);
}

// "W x H, C channels (R,G,B)": the size part of a note; `img` gives the
// channels.
inline std::string size_text(int width, int height, const Image& img)
{
    std::string t = std::to_string(width) + "x" + std::to_string(height) + ", "
                    + std::to_string(img.channels) + " channel"
                    + (img.channels == 1 ? "" : "s");
    if (!img.channel_names.empty()) {
        t += " (";
        for (std::size_t c = 0; c < img.channel_names.size(); ++c)
            t += (c ? "," : "") + img.channel_names[c];
        t += ")";
    }
    return t;
}

// "wrote PATH: W x H, C channels (R,G,B), FORMAT TYPE[, N MIP levels]":
// the note on each output.
inline void note_written(const Notes& notes, const std::string& path, int width, int height,
                         const Image& img, const std::string& fmt, DataFormat df,
                         std::size_t levels, const char* kind = "")
{
    if (!notes)
        return;
    std::string t = "wrote " + path + ": " + size_text(width, height, img) + ", " + fmt + " "
                    + name_of(data_format_names, df) + kind;
    if (levels > 1)
        t += ", " + std::to_string(levels) + " MIP levels";
    note(notes, t);
}

// `img` as the stored type `df` holds it: a value beyond the type's finite
// range (a sum that outgrew a float, a half's 65504) saturates to its
// largest; NaN, which finite inputs never give, is refused before anything
// is written. Itself when nothing needs changing, else a copy in `tmp`.
const Image& storable(const Image& img, DataFormat df, const std::string& path, Image& tmp);

// Runs f, turning library and system exceptions into an Error about `file`.
template <class F> auto guarded(const std::string& file, const char* doing, F f)
{
    try {
        return f();
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw Error(file, std::string("out of memory trying to ") + doing);
    } catch (const std::exception& e) {
        throw Error(file, std::string("cannot ") + doing + ": " + e.what());
    }
}

} // namespace texkit::detail
