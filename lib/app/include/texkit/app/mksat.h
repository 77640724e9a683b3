// mksat's run: an image file in, its summed-area table file out.
#pragma once

#include <string>

#include "texkit/algo/sat.h"
#include "texkit/io/io.h"

namespace texkit {

// mksat's library entry point. `type_name` "" picks uint32 for 8/16-bit
// inputs and float otherwise; `offset` "" picks mean for float tables.
struct SatJob {
    ReadOptions read;
    WriteOptions write;
    std::string type_name;
    std::string offset;
    bool squared = false;
    int verify_boxes = 0;  // 0: no check
    Progress progress;     // the whole run: reading, summing, writing
    Notes notes;           // the table chosen
};
SatCheck make_sat(const std::string& input, const std::string& output,
                  const SatJob& job);

}  // namespace texkit
