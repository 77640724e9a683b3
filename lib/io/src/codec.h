// The one interface every image reader implements: texkit's EXR reader,
// its PNG reader and OpenImageIO's module. Plain data and texkit's
// header-only types, so the module needs nothing else from texkit.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "texkit/core/image.h"

namespace texkit::codec {

// What a file's header says.
struct Header {
    int width = 0, height = 0, depth = 1, channels = 0;
    bool deep = false;
    std::vector<std::string> channel_names;
    int alpha_channel = -1;
    DataFormat format = DataFormat::unknown;
    std::string colorspace;  // the file's oiio:ColorSpace, "" if none
    std::string format_name; // "png", "tiff", ...
    // The string attributes texkit acts on (wrapmodes, texkit:...).
    std::map<std::string, std::string> attributes;
};

class Reader {
public:
    virtual ~Reader()                    = default;
    virtual const Header& header() const = 0;
    // All pixels of subimage 0, level 0 as interleaved floats.
    virtual void read(float* dst) = 0;
};

} // namespace texkit::codec
