// The one thread pool of texkit (its own: a fixed team, a barrier per
// job), and its one knob.
#pragma once

#include <cstdint>
#include <functional>

#include "texkit/core/progress.h"

namespace texkit {

// Number of worker threads for texkit's loops (the file layer sizes its
// codecs' pools from it). 0 = one per core (the default).
void set_threads(int n);
int threads(); // the effective count (>= 1)

// Calls fn(b, e) on disjoint sub-ranges covering [begin, end), in parallel.
// Each index is handled by exactly one call, so writing to per-index outputs
// gives results independent of the thread count. `grain` is the smallest
// range worth a task.
void parallel_for(int64_t begin, int64_t end, const std::function<void(int64_t, int64_t)>& fn,
                  int64_t grain = 1);
// The same, reporting progress: with a callback the range runs in about 64
// slices, one after the other, and progress is called on the calling
// thread after each. Which call handles which index may differ from the
// plain form; as there, nothing else does.
void parallel_for(int64_t begin, int64_t end, const std::function<void(int64_t, int64_t)>& fn,
                  int64_t grain, const Progress& progress);

} // namespace texkit
