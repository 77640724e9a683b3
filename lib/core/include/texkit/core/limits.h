// texkit's one fixed limit: channels per image. Fixed, not a knob, because
// every per-texel loop keeps its channels' sums in arrays of this size on
// the stack.
#pragma once

namespace texkit {

constexpr int max_channels = 64;

} // namespace texkit
