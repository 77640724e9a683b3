// The OpenImageIO side of texkit, loaded on first use.
//
// Why a plugin: OpenImageIO as Debian builds it links about 260 shared
// libraries (OpenCV, GDAL, ffmpeg, OpenVDB, ...); loading and relocating
// them costs ~0.33 s per process, before main(). texkit reads and writes
// OpenEXR through OpenEXR directly (and reads PNG through libpng), so an
// EXR-to-EXR run never needs OIIO:
// the tools link only OpenEXR, and this module (libtexkit-oiio.so, beside
// the tools in ../lib/texkit) is opened with dlopen() when a file in
// another format, or an OpenColorIO colour space, is met.
//
// The interface is plain data and texkit's header-only types, so the module
// needs nothing from the tools' own code; it throws texkit::Error.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "texkit/core/image.h"
#include "texkit/io/options.h"

#include "codec.h"

namespace texkit::plugin {

class Backend {
public:
    virtual ~Backend()              = default;
    virtual void set_threads(int n) = 0;
    // `memory`: the whole file (stdin), or null to open `path`. `format`:
    // OIIO's format name from the magic bytes, "" to let OIIO decide.
    virtual std::unique_ptr<codec::Reader> open(const std::string& path,
                                                const std::vector<unsigned char>* memory,
                                                const std::string& format) = 0;
    // Writes images (one, or MIP levels) in `fmt` to `file_path` (a file
    // that may be seeked). `error_name` is the name errors use.
    // The images are in the encoding `colorspace` ("" for data).
    virtual void write(const std::string& error_name, const std::string& file_path,
                       const std::vector<const Image*>& levels, const std::string& fmt,
                       DataFormat df, const WriteOptions& opts, const std::string& colorspace,
                       const std::string& date) = 0;
    // A table of uint32/float/double values as a TIFF.
    virtual void write_tiff_table(const std::string& error_name, const std::string& file_path,
                                  const Image& proto, DataFormat type, const void* data,
                                  const WriteOptions& opts, const std::string& date) = 0;
    // OpenColorIO through OIIO's ColorConfig (`config`: "" = $OCIO or
    // built-in).
    virtual bool has_colorspace(const std::string& config, const std::string& name) = 0;
    // True if the config marks the colour space as data (OCIO's isdata).
    virtual bool is_data_colorspace(const std::string& config, const std::string& name) = 0;
    // Converts the first `ncolour` channels of every pixel in place.
    virtual void convert(const std::string& config, const std::string& from,
                         const std::string& to, float* pixels, int width, int height,
                         int channels, int ncolour) = 0;
};

// The backend, loaded on the first call; throws Error (naming `why`, the
// file or feature that needs it) when the module cannot be loaded.
Backend& oiio(const std::string& why);

} // namespace texkit::plugin

// The module's one entry point.
extern "C" texkit::plugin::Backend* texkit_oiio_backend();
