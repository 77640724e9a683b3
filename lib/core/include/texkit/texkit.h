// texkit — the library behind the texkit command-line tools.
//
// Four layers (lib/<layer>/), one CMake target each, each using only the
// ones before it:
//   core/  Image, Error and TEXKIT_CHECK, the thread pool, progress and
//          notes, wrap and sampling, enum name tables, the channel cap, the
//          arithmetic (math.h: pi and the vector template; simd.h), and
//          memory: large buffers in transparent huge pages (allocate_large,
//          huge_pages.cpp, which also routes the program's operator new for
//          blocks of 8 MiB up). No file I/O.
//   algo/  the algorithms, one family a folder (mip, bump, filter, env,
//          ibl, gpu, render; lib/README.md): Images and plain parameter
//          structs in, Images out. No files, no command line.
//   io/    files: read_image / RowReader, write_image / TextureWriter,
//          atomic all-or-nothing outputs, colour spaces (OCIO).
//   app/   the shared command line and one run per tool: options -> read ->
//          algorithm -> write. Only here are flags known; the layers below
//          name a parameter with option("name") and the CLI spells it
//          "--name".
//
// Common principles (they hold for every header unless it says otherwise):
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
//  * Sizes are checked before anything is allocated (io/options.h Limits;
//    channels: core/limits.h).
//  * Threads: every parallel loop goes through parallel.h, one pool, one
//    knob (set_threads). Results never depend on the thread count: each
//    output element is computed by exactly one task, and reductions are
//    done in a fixed order.
//  * Long operations take an optional Progress callback (core/progress.h)
//    and call it from the calling thread only; reads and writes take Notes
//    (what a file holds, what was written), printed under --verbose.
#pragma once

namespace texkit {

// The texkit version, "MAJOR.MINOR.PATCH".
const char* version();

} // namespace texkit
