// Every output of a run appears complete, together with the others, or not
// at all; and none replaces a file the run reads (lib/io/src/output_file.h
// has how).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace texkit {

// The outputs of one run appear together or not at all. While a group is
// open, each finished output waits; publish() puts them all in place, in
// the order they were finished. A group destroyed unpublished (an error)
// drops every one of them: nothing the run wrote is left. Groups nest; only
// the outermost publishes. While a group is open every file read is
// recorded, and an output that names one (links resolved, by device and
// inode), or names another output of the run, is a usage Error. The tools
// open one group around their whole run.
class OutputGroup {
public:
    OutputGroup();
    ~OutputGroup();
    OutputGroup(const OutputGroup&)            = delete;
    OutputGroup& operator=(const OutputGroup&) = delete;
    void publish();

private:
    bool published_ = false;
};

// An output kept in memory instead of a file (the glTF pass gathers its
// KTX2 images so, to put them in the one file it writes): while it lives,
// any writer given name() as its target (write_text, TextureWriter,
// make_mip_texture) writes here; bytes() holds the file once the writer
// has finished it. It is not a file of the run: no group holds it back.
class MemoryOutput {
public:
    // `name`: the target's name, also what messages call it; its extension
    // picks the format as a file's would ("scene.glb#images3.ktx2").
    explicit MemoryOutput(std::string name);
    ~MemoryOutput();
    MemoryOutput(const MemoryOutput&)            = delete;
    MemoryOutput& operator=(const MemoryOutput&) = delete;
    const std::string& name() const { return name_; }
    const std::vector<uint8_t>& bytes() const { return bytes_; }

private:
    std::string name_;
    std::vector<uint8_t> bytes_;
};

// A folder of outputs (diffuse-convolve --bundle) made whole or not at
// all: the files are written into a new folder under a hidden name beside
// `target` (".texkit-XXXXXXXXXX"; a signal removes it with the files in
// progress), which commit() moves to `target`. An existing `target` is
// replaced only when every entry in it passes `replaceable` (what an
// earlier run of the same kind wrote); otherwise, or when `target` is not a
// folder, the constructor throws a usage Error before any work. Afterwards
// the folder holds this run's files only. Destroyed uncommitted, the hidden
// folder is removed and `target` is as it was.
class FolderOutput {
public:
    FolderOutput(const std::string& target, bool (*replaceable)(const std::string& name));
    ~FolderOutput();
    FolderOutput(const FolderOutput&)            = delete;
    FolderOutput& operator=(const FolderOutput&) = delete;
    // Where the outputs go now: the hidden folder, with a trailing '/'.
    const std::string& path() const { return path_; }
    void commit();

private:
    std::string target_, hidden_, path_;
    bool replace_ = false;
    int slot_     = -1;
};

// Records a file that is read other than as an image (a text file, a colour
// config), so that no output of the open group replaces it (a usage Error
// if one already does).
void note_input_file(const std::string& path);

// Deletes the named temporary outputs in progress (only filesystems with no
// unnamed files need them). Async-signal-safe: the CLI calls it from its
// signal handlers.
void remove_temporary_outputs() noexcept;

// The part of a path after its last '/' (the whole path when it has none).
std::string base_name(const std::string& path);
// The folder a path names a file in: the part before its last '/' ("."
// when it has none, "/" for a file at the root).
std::string folder_name(const std::string& path);

} // namespace texkit
