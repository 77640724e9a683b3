// mksat's run: an image file in, its summed-area table file out.
#pragma once

#include <optional>
#include <string>

#include "texkit/algo/mip/sat.h"
#include "texkit/io/io.h"

namespace texkit {

// mksat's run.
struct SatJob {
    ReadOptions read;
    WriteOptions write;
    std::optional<SatType> type;     // none: uint32 for 8/16-bit inputs, else float
    std::optional<bool> offset_mean; // none: for float tables
    bool squared     = false;
    int verify_boxes = 0; // 0: no check
    Progress progress;    // the whole run: reading, summing, writing
    Notes notes;          // the table chosen
};
SatCheck make_sat(const std::string& input, const std::string& output, const SatJob& job);

} // namespace texkit
