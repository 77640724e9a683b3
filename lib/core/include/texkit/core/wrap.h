// Wrap modes: what a texel index outside [0, n) refers to.
#pragma once

#include "texkit/core/names.h"

namespace texkit {

enum class Wrap {
    black,    // outside is zero (transparent black)
    clamp,    // outside repeats the edge texel
    periodic, // the image tiles the plane
    mirror,   // the image is reflected at each edge: ... 1 0 | 0 1 ... n-1 | n-1 ...
};

struct Wrap2D {
    Wrap s = Wrap::clamp; // along x (columns)
    Wrap t = Wrap::clamp; // along y (rows)
};

// The names OIIO's TextureSystem uses in the "wrapmodes" attribute (and
// its synonym "repeat").
inline constexpr Named<Wrap> wrap_names[] = {
    { "black", Wrap::black },     { "clamp", Wrap::clamp },   { "periodic", Wrap::periodic },
    { "repeat", Wrap::periodic }, { "mirror", Wrap::mirror },
};

// Maps index i to [0, n) by the wrap mode; returns -1 for black outside.
// n must be >= 1.
inline int wrap_index(int i, int n, Wrap w)
{
    if (i >= 0 && i < n)
        return i;
    switch (w) {
    case Wrap::black: return -1;
    case Wrap::clamp: return i < 0 ? 0 : n - 1;
    case Wrap::periodic: {
        int r = i % n;
        return r < 0 ? r + n : r;
    }
    case Wrap::mirror: {
        int period = 2 * n;
        int r      = i % period;
        if (r < 0)
            r += period;
        return r < n ? r : period - 1 - r;
    }
    }
    return -1;
}

} // namespace texkit
