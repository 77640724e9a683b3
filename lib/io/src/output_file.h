// Where a run's outputs are made, and the rule that they appear whole, all
// together, and never over a file the run reads.
//
// An output in progress is invisible by construction: a regular file (or a
// name that does not exist yet) is written to an unnamed file in the
// target's folder (Linux O_TMPFILE) that commit links into place, so a
// crash, SIGKILL or a CPU or file-size limit leaves nothing. Where the
// filesystem has no unnamed files, a named ".texkit-XXXXXX" in the folder
// stands in, and the signal handler removes it. Either way the descriptor is
// held to the end: the file is reopened through /proc/self/fd, never through
// its folder's path, so renaming the folder mid-run changes nothing.
//
// A target that is not a regular file ("-", /dev/stdout, a character device
// such as /dev/null, a FIFO) is a stream: the bytes are spooled to an
// anonymous memory file (writers may seek, as TIFF's must) and copied to it
// at commit; the device or pipe itself is never replaced.
#pragma once

#include <memory>
#include <string>

namespace texkit::detail {

class OutputFile {
public:
    // Checks the target (folder exists, not a folder, not a file this run
    // reads, not another output of this run) and opens the file to write.
    // Throws Error (usage errors for the identity checks).
    explicit OutputFile(const std::string& target);
    ~OutputFile(); // discards the output unless committed
    OutputFile(const OutputFile&)            = delete;
    OutputFile& operator=(const OutputFile&) = delete;

    // A name writers open the file by ("/proc/self/fd/N").
    const std::string& path() const;
    // The output is complete: it appears now, or when the open OutputGroup
    // (texkit/io.h) publishes.
    void commit();

    struct State;

private:
    std::unique_ptr<State> s_;
};

} // namespace texkit::detail
