// texkit — the core library behind the texkit command-line tools.
//
// Common principles (they hold for every header in texkit/ unless it says
// otherwise):
//
//  * Pixels are float, row-major, channels interleaved, top row first
//    (row 0 is the top of the picture, as in every file format texkit reads).
//  * Texel coordinates: texel (i, j) covers [i, i+1) x [j, j+1); its centre
//    is at (i + 0.5, j + 0.5). Normalised coordinates s = x / width,
//    t = y / height, t growing downwards.
//  * Colour: an Image says what colour encoding its pixels are in
//    (Image::colorspace). Algorithms that filter colour expect linear light;
//    the io/color functions linearise on the way in and re-encode on the way
//    out. Data images (heights, normals, tables) are never colour-converted.
//  * Errors: every failure is reported by throwing texkit::Error (error.h),
//    which carries the file it concerns, a message, and whether it is a
//    usage error (exit 2) or a runtime failure (exit 1). The library never
//    prints, never exits, and never leaves a partial output file behind.
//  * Sizes are checked before anything is allocated (io.h Limits).
//  * Threads: every parallel loop goes through parallel.h, one pool, one
//    knob (set_threads). Results never depend on the thread count: each
//    output element is computed by exactly one task, and reductions are
//    done in a fixed order.
//  * Long operations take an optional Progress callback (progress.h) and
//    call it from the calling thread only.
#pragma once

namespace texkit {

// The texkit version, "MAJOR.MINOR.PATCH".
const char* version();

}  // namespace texkit
