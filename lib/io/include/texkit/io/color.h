// Colour encodings and non-finite values.
//
// The built-in encodings "linear" and "sRGB" (IEC 61966-2-1 piecewise curve)
// work without any OpenColorIO config. Any other name is looked up in the
// OCIO config: --colorconfig FILE, else $OCIO, else OIIO's built-in one.
// Alpha is never converted.
#pragma once

#include <string>

#include "texkit/core/image.h"
#include "texkit/io/options.h"

namespace texkit {

// The OCIO config file to use for non-built-in colour spaces ("" = $OCIO or
// built-in). Set once by the CLI before any conversion.
void set_color_config(const std::string& path);

// True if `name` is a colour space texkit can convert from/to.
bool known_colorspace(const std::string& name);

// True if `name` says the values are data, never colour-converted: "data",
// "raw", "Non-Color" (any case), or an OCIO colour space with isdata.
bool is_data_colorspace(const std::string& name);

// True if the names denote the same encoding ("Linear" and "linear" do).
bool same_colorspace(const std::string& a, const std::string& b);

// Converts img's pixels from img.colorspace to `to` and sets img.colorspace.
// A no-op when they are the same, or when either is "data". With
// `premultiplied` (colour times alpha, as EXR holds it) the conversion is
// of the straight colour: divided by alpha before, multiplied after (as
// maketx --unpremult; a curve of premultiplied colour is wrong at every
// partly covered texel). Texels of alpha 0 are converted as they are.
void convert_colorspace(Image& img, const std::string& to, bool premultiplied = false);

float srgb_to_linear(float v);
float linear_to_srgb(float v);

// Applies the policy; `file` names the input in the error for FixNan::error.
// `first_row`: the row of the whole image that img's row 0 is (for bands).
// Returns the number of values replaced.
std::size_t fix_nonfinite(Image& img, FixNan policy, const std::string& file,
                          int first_row = 0);

} // namespace texkit
