#include "output_file.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio> // renameat2
#include <cstring>
#include <mutex>
#include <random>
#include <vector>

#include <dirent.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "texkit/core/error.h"
#include "texkit/io/outputs.h"

namespace texkit {

namespace {

std::string errno_text()
{
    return std::strerror(errno);
}

// ---- Named temporaries, removable from a signal handler --------------------

constexpr int max_temps = 64;
constexpr int max_path  = 4096;
char g_temp_paths[max_temps][max_path];
std::atomic<bool> g_temp_used[max_temps];
std::atomic<bool> g_temp_is_dir[max_temps]; // a hidden output folder: rmdir, after the files

int register_temp(const std::string& path)
{
    if (path.size() >= max_path)
        return -1;
    for (int i = 0; i < max_temps; ++i) {
        bool expected = false;
        if (g_temp_used[i].compare_exchange_strong(expected, true)) {
            std::memcpy(g_temp_paths[i], path.c_str(), path.size() + 1);
            return i;
        }
    }
    return -1;
}

void unregister_temp(int& slot)
{
    if (slot >= 0)
        g_temp_used[slot].store(false);
    slot = -1;
}

} // namespace

std::string folder_name(const std::string& path)
{
    auto slash = path.rfind('/');
    if (slash == std::string::npos)
        return ".";
    if (slash == 0)
        return "/";
    return path.substr(0, slash);
}

std::string base_name(const std::string& path)
{
    auto slash = path.rfind('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

namespace {

// A short random name in a folder: temporary names must fit where the
// target's name (up to the filesystem's 255 bytes) already does not leave room.
std::string temp_name()
{
    static const char chars[] =
        "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
    static std::mt19937_64 rng(std::random_device {}() ^ uint64_t(getpid()));
    std::string n = ".texkit-";
    for (int i = 0; i < 10; ++i)
        n += chars[rng() % (sizeof chars - 1)];
    return n;
}

struct FileId {
    dev_t dev = 0;
    ino_t ino = 0;
    bool operator==(const FileId& o) const { return dev == o.dev && ino == o.ino; }
};

bool file_id(const std::string& path, FileId& id, struct stat* out = nullptr)
{
    struct stat st;
    if (stat(path.c_str(), &st) != 0)
        return false;
    id = { st.st_dev, st.st_ino };
    if (out)
        *out = st;
    return true;
}

// What the open group knows of this run's files.
struct Input {
    FileId id;
    std::string name;
};
struct Output {
    FileId folder;    // the target's folder
    std::string base; // the target's name in it
    bool exists = false;
    FileId id;                   // the file it replaces, if it exists
    std::string name;            // as the user gave it
    bool regular_stream = false; // a stream that is a regular file (1>>file)
};

std::mutex g_mutex;
int g_depth = 0;
std::vector<Input> g_inputs;
std::vector<Output> g_outputs;
std::vector<std::unique_ptr<detail::OutputFile::State>> g_pending;
// The MemoryOutputs alive, by name: their bytes are filled at commit.
std::vector<std::pair<std::string, std::vector<uint8_t>*>> g_memory;

} // namespace

struct detail::OutputFile::State {
    std::string target;                     // the user's name for it
    bool stream                  = false;   // copied to a stream at commit
    bool stdout_fd               = false;   // the stream is file descriptor 1
    std::vector<uint8_t>* memory = nullptr; // a MemoryOutput's bytes, filled at commit
    int fd                       = -1;      // the file being written (unnamed, named or spool)
    int dirfd                    = -1;      // the target's folder
    std::string base;                       // the target's name in that folder
    std::string named; // a named temporary's name in the folder ("" if unnamed)
    int slot = -1;     // its entry in the signal handler's table
    std::string path;  // /proc/self/fd/N

    ~State() { discard(); }

    void discard() noexcept
    {
        if (!named.empty() && dirfd >= 0)
            unlinkat(dirfd, named.c_str(), 0);
        named.clear();
        unregister_temp(slot);
        close_all();
    }
    void close_all() noexcept
    {
        if (fd >= 0)
            close(fd);
        if (dirfd >= 0)
            close(dirfd);
        fd = dirfd = -1;
    }
    void publish();
    bool link_new();
    void stage();
    void place();
    void copy_to_stream();
};

namespace {

void write_all(int fd, const unsigned char* p, std::size_t n, const std::string& target)
{
    while (n > 0) {
        ssize_t w = ::write(fd, p, n);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            throw Error(target, target == "-" ? "cannot write standard output: " + errno_text()
                                              : "cannot write: " + errno_text());
        }
        p += w;
        n -= std::size_t(w);
    }
}

} // namespace

void detail::OutputFile::State::copy_to_stream()
{
    int out = 1;
    if (!stdout_fd) {
        out = open(target.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
        if (out < 0)
            throw Error(target, "cannot write: " + errno_text());
        if (isatty(out)) {
            close(out);
            throw usage_error("refusing to write an image to a terminal ('" + target + "')");
        }
    }
    unsigned char buf[1 << 16];
    off_t at = 0;
    try {
        for (;;) {
            ssize_t n = pread(fd, buf, sizeof buf, at);
            if (n < 0 && errno == EINTR)
                continue;
            if (n < 0)
                throw Error(target, "cannot read back the finished output: " + errno_text());
            if (n == 0)
                break;
            write_all(out, buf, std::size_t(n), target);
            at += n;
        }
    } catch (...) {
        if (!stdout_fd)
            close(out);
        throw;
    }
    if (!stdout_fd && close(out) != 0)
        throw Error(target, "cannot write: " + errno_text());
}

// A new target (nothing at its name): the unnamed file linked straight to
// it, as linkat never replaces a name, so no moment of the run leaves a
// temporary name behind, even for a SIGKILL. False when the name exists
// (or the file has a name already): then stage() and place().
bool detail::OutputFile::State::link_new()
{
    if (!named.empty())
        return false;
    if (linkat(AT_FDCWD, path.c_str(), dirfd, base.c_str(), AT_SYMLINK_FOLLOW) != 0)
        return false;
    close_all();
    return true;
}

// A file's finished bytes under a temporary name in the target's folder
// (a named temporary already is; an unnamed one is linked there), ready to
// be renamed over the target.
void detail::OutputFile::State::stage()
{
    if (!named.empty())
        return;
    for (int attempt = 0;; ++attempt) {
        std::string t = temp_name();
        slot          = register_temp(folder_name(target) + "/" + t);
        if (linkat(AT_FDCWD, path.c_str(), dirfd, t.c_str(), AT_SYMLINK_FOLLOW) == 0) {
            named = t;
            return;
        }
        unregister_temp(slot);
        if (errno != EEXIST || attempt > 100)
            throw Error(target, "cannot put the finished output in place: " + errno_text());
    }
}

void detail::OutputFile::State::place()
{
    if (renameat(dirfd, named.c_str(), dirfd, base.c_str()) != 0)
        throw Error(target, "cannot move the finished output into place: " + errno_text());
    named.clear();
    unregister_temp(slot);
    close_all();
}

void detail::OutputFile::State::publish()
{
    if (stream) {
        copy_to_stream();
        close_all();
        return;
    }
    if (link_new())
        return;
    stage();
    place();
}

detail::OutputFile::OutputFile(const std::string& target) : s_(std::make_unique<State>())
{
    State& s = *s_;
    s.target = target;
    {
        std::lock_guard<std::mutex> lock(g_mutex);
        for (auto& [name, bytes] : g_memory)
            if (name == target)
                s.memory = bytes;
    }
    if (s.memory) { // spooled like a stream, never a file
        s.fd = memfd_create("texkit-memory", MFD_CLOEXEC);
        if (s.fd < 0)
            throw Error(target, "cannot make a buffer for the output: " + errno_text());
        s.path = "/proc/self/fd/" + std::to_string(s.fd);
        return;
    }
    struct stat st;
    bool exists = target != "-" && stat(target.c_str(), &st) == 0;
    if (exists && S_ISDIR(st.st_mode))
        throw Error(target, "cannot write: it is a folder");
    // Streams: standard output, devices, pipes; and anything under /dev or
    // /proc, whose entries are links to what they stand for.
    s.stdout_fd = target == "-" || target == "/dev/stdout" || target == "/proc/self/fd/1"
                  || target == "/dev/fd/1";
    s.stream = s.stdout_fd || (exists && !S_ISREG(st.st_mode)) || target.rfind("/dev/", 0) == 0
               || target.rfind("/proc/", 0) == 0;
    if (s.stdout_fd && isatty(1))
        throw usage_error("refusing to write an image to a terminal; "
                          "redirect standard output or use -o FILE");

    Output out;
    out.name = target;
    if (!s.stream) {
        std::string dir = folder_name(target);
        s.base          = base_name(target);
        struct stat ds;
        if (stat(dir.c_str(), &ds) != 0)
            throw Error(target, "cannot write: folder " + dir + ": " + errno_text());
        if (!S_ISDIR(ds.st_mode))
            throw Error(target, "cannot write: " + dir + " is not a folder");
        out.folder = { ds.st_dev, ds.st_ino };
        out.base   = s.base;
        out.exists = exists;
        if (exists)
            out.id = { st.st_dev, st.st_ino };
    } else {
        // A stream may still be a file the run reads (1<>in.exr, or
        // /dev/fd/7 opened on it): known by its descriptor's identity.
        struct stat fs;
        const bool known = s.stdout_fd ? fstat(1, &fs) == 0 : (exists && (fs = st, true));
        if (known) {
            out.exists         = true;
            out.id             = { fs.st_dev, fs.st_ino };
            out.regular_stream = S_ISREG(fs.st_mode);
        }
    }
    {
        std::lock_guard<std::mutex> lock(g_mutex);
        if (g_depth > 0) {
            for (const Input& in : g_inputs)
                if (out.exists && (!s.stream || out.regular_stream) && in.id == out.id)
                    throw usage_error(
                        (s.stdout_fd ? "standard output" : "output '" + target + "'")
                        + " is the input '" + in.name + "'; it would destroy it");
            for (const Output& o : g_outputs) {
                bool same = s.stream ? (o.name == target && !s.stdout_fd)
                                     : (o.folder == out.folder && o.base == out.base)
                                           || (o.exists && out.exists && o.id == out.id);
                if (same)
                    throw usage_error(
                        "output '" + target + "' is written twice by this run"
                        + (o.name != target ? " (also as '" + o.name + "')" : ""));
            }
            g_outputs.push_back(out);
        }
    }

    if (s.stream) {
        s.fd = memfd_create("texkit-output", MFD_CLOEXEC);
        if (s.fd < 0)
            throw Error(target, "cannot make a buffer for the output: " + errno_text());
    } else {
        std::string dir = folder_name(target);
        s.dirfd         = open(dir.c_str(), O_PATH | O_DIRECTORY | O_CLOEXEC);
        if (s.dirfd < 0)
            throw Error(target, "cannot write in folder " + dir + ": " + errno_text());
        s.fd = open(dir.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0666);
        if (s.fd < 0 && (errno == EOPNOTSUPP || errno == EISDIR || errno == EINVAL)) {
            // No unnamed files here: a named temporary, removed on signals.
            for (int attempt = 0; s.fd < 0; ++attempt) {
                std::string t = temp_name();
                s.slot        = register_temp(dir + "/" + t);
                s.fd = openat(s.dirfd, t.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
                if (s.fd >= 0)
                    s.named = t;
                else
                    unregister_temp(s.slot);
                if (s.fd < 0 && (errno != EEXIST || attempt > 100))
                    break;
            }
        }
        if (s.fd < 0)
            throw Error(target, "cannot write in folder " + dir + ": " + errno_text());
    }
    s.path = "/proc/self/fd/" + std::to_string(s.fd);
}

detail::OutputFile::~OutputFile() = default;

const std::string& detail::OutputFile::path() const
{
    return s_->path;
}

void detail::OutputFile::commit()
{
    if (s_->memory) {
        std::unique_ptr<State> s = std::move(s_);
        struct stat st;
        if (fstat(s->fd, &st) != 0)
            throw Error(s->target, "cannot read back the finished output: " + errno_text());
        s->memory->resize(std::size_t(st.st_size));
        std::size_t at = 0;
        while (at < s->memory->size()) {
            ssize_t n = pread(s->fd, s->memory->data() + at, s->memory->size() - at, off_t(at));
            if (n < 0 && errno == EINTR)
                continue;
            if (n <= 0)
                throw Error(s->target, "cannot read back the finished output: " + errno_text());
            at += std::size_t(n);
        }
        return; // the State's destructor closes the buffer
    }
    std::unique_lock<std::mutex> lock(g_mutex);
    if (g_depth > 0) {
        g_pending.push_back(std::move(s_));
        return;
    }
    lock.unlock();
    std::unique_ptr<State> s = std::move(s_);
    s->publish();
}

MemoryOutput::MemoryOutput(std::string name) : name_(std::move(name))
{
    std::lock_guard<std::mutex> lock(g_mutex);
    g_memory.push_back({ name_, &bytes_ });
}

MemoryOutput::~MemoryOutput()
{
    std::lock_guard<std::mutex> lock(g_mutex);
    g_memory.erase(std::remove_if(g_memory.begin(), g_memory.end(),
                                  [&](const auto& m) { return m.second == &bytes_; }),
                   g_memory.end());
}

void note_input_file(const std::string& path)
{
    FileId id;
    if (path == "-" || !file_id(path, id))
        return;
    std::lock_guard<std::mutex> lock(g_mutex);
    if (g_depth == 0)
        return;
    for (const Output& o : g_outputs)
        if (o.exists && o.id == id && (o.regular_stream || o.folder.ino != 0))
            throw usage_error("output '" + o.name + "' is the input '" + path
                              + "'; it would destroy it");
    g_inputs.push_back({ id, path });
}

OutputGroup::OutputGroup()
{
    std::lock_guard<std::mutex> lock(g_mutex);
    ++g_depth;
}

OutputGroup::~OutputGroup()
{
    std::vector<std::unique_ptr<detail::OutputFile::State>> drop;
    {
        std::lock_guard<std::mutex> lock(g_mutex);
        if (--g_depth > 0 || published_)
            return;
        drop.swap(g_pending); // each one's destructor discards it
        g_inputs.clear();
        g_outputs.clear();
    }
}

void OutputGroup::publish()
{
    std::vector<std::unique_ptr<detail::OutputFile::State>> ready;
    {
        std::lock_guard<std::mutex> lock(g_mutex);
        if (g_depth > 1)
            return; // the outermost group publishes
        ready.swap(g_pending);
        g_inputs.clear();
        g_outputs.clear();
        published_ = true;
    }
    // Streams first: they are the outputs that can fail on the way out
    // (/dev/full, a closed pipe), and while they are written no file has
    // been touched yet.
    for (auto& s : ready)
        if (s->stream)
            s->publish();
    // Then every file at once, all or nothing: each new file is staged
    // beside its target, each file it replaces is kept under a second
    // temporary name, and only then are the new ones renamed over their
    // targets. If one rename fails, the ones done are undone: the kept files
    // go back (or the new ones are removed where nothing was there), so a
    // failed run leaves every path as it was.
    struct Placing {
        detail::OutputFile::State* s;
        int dir;
        std::string backup; // the replaced file's kept name ("" if none)
        int backup_slot = -1;
        bool placed     = false;
    };
    std::vector<Placing> files;
    auto undo = [&] {
        for (auto& p : files) {
            if (p.placed) {
                if (!p.backup.empty())
                    renameat(p.dir, p.backup.c_str(), p.dir, p.s->base.c_str());
                else
                    unlinkat(p.dir, p.s->base.c_str(), 0);
            } else if (!p.backup.empty()) {
                unlinkat(p.dir, p.backup.c_str(), 0);
            }
            unregister_temp(p.backup_slot);
            close(p.dir);
        }
        files.clear();
    };
    try {
        for (auto& s : ready) {
            if (s->stream)
                continue;
            files.push_back({ s.get(), dup(s->dirfd), "" });
            if (s->link_new())
                files.back().placed = true; // a new name: in place already
            else
                s->stage();
        }
        for (auto& p : files) {
            if (p.placed)
                continue;
            for (int attempt = 0;; ++attempt) {
                std::string t = temp_name();
                p.backup_slot = register_temp(folder_name(p.s->target) + "/" + t);
                if (linkat(p.dir, p.s->base.c_str(), p.dir, t.c_str(), 0) == 0) {
                    p.backup = t;
                    break;
                }
                unregister_temp(p.backup_slot);
                if (errno == ENOENT)
                    break; // nothing there to keep
                if (errno != EEXIST || attempt > 100)
                    throw Error(p.s->target,
                                "cannot keep the file it replaces until the run is done: "
                                    + errno_text());
            }
        }
        for (auto& p : files) {
            if (p.placed)
                continue;
            p.s->place();
            p.placed = true;
        }
    } catch (...) {
        undo();
        throw;
    }
    for (auto& p : files) {
        if (!p.backup.empty())
            unlinkat(p.dir, p.backup.c_str(), 0);
        unregister_temp(p.backup_slot);
        close(p.dir);
    }
}

void remove_temporary_outputs() noexcept
{
    for (int i = 0; i < max_temps; ++i)
        if (g_temp_used[i].load() && !g_temp_is_dir[i].load())
            unlink(g_temp_paths[i]);
    for (int i = 0; i < max_temps; ++i)
        if (g_temp_used[i].load() && g_temp_is_dir[i].load())
            rmdir(g_temp_paths[i]);
}

namespace {

// The names in a folder (no "." or ".."); false if it cannot be read.
bool folder_entries(const std::string& dir, std::vector<std::string>& names)
{
    DIR* d = opendir(dir.c_str());
    if (!d)
        return false;
    while (dirent* e = readdir(d)) {
        std::string n = e->d_name;
        if (n != "." && n != "..")
            names.push_back(n);
    }
    closedir(d);
    std::sort(names.begin(), names.end());
    return true;
}

} // namespace

FolderOutput::FolderOutput(const std::string& target,
                           bool (*replaceable)(const std::string& name))
{
    target_ = target;
    while (target_.size() > 1 && target_.back() == '/')
        target_.pop_back();
    struct stat st;
    if (lstat(target_.c_str(), &st) == 0) {
        if (!S_ISDIR(st.st_mode))
            throw usage_error("'" + target + "' exists and is not a folder");
        std::vector<std::string> names;
        if (!folder_entries(target_, names))
            throw Error(target, "cannot read the folder: " + errno_text());
        for (const std::string& n : names)
            if (!replaceable(n))
                throw usage_error("'" + target + "' holds '" + printable(n)
                                  + "', which this run does not write; name a new or empty "
                                    "folder (the folder is replaced whole)");
        replace_ = true;
    }
    const std::string parent = folder_name(target_);
    for (int attempt = 0;; ++attempt) {
        hidden_ = parent + "/" + temp_name();
        slot_   = register_temp(hidden_);
        if (slot_ >= 0)
            g_temp_is_dir[slot_].store(true);
        if (mkdir(hidden_.c_str(), 0777) == 0)
            break;
        const int e = errno;
        if (slot_ >= 0) {
            g_temp_is_dir[slot_].store(false);
            unregister_temp(slot_);
        }
        if (e != EEXIST || attempt > 100)
            throw Error(target,
                        "cannot make the folder in " + parent + ": " + std::strerror(e));
    }
    path_ = hidden_ + "/";
}

FolderOutput::~FolderOutput()
{
    if (hidden_.empty())
        return;
    std::vector<std::string> names; // a failed run's outputs were never placed: none
    folder_entries(hidden_, names);
    for (const std::string& n : names)
        unlink((hidden_ + "/" + n).c_str());
    rmdir(hidden_.c_str());
    if (slot_ >= 0) {
        g_temp_is_dir[slot_].store(false);
        unregister_temp(slot_);
    }
}

void FolderOutput::commit()
{
    // Into place atomically: renamed to a new name, or exchanged with the
    // folder it replaces, whose old files are then removed.
    const unsigned flags = replace_ ? RENAME_EXCHANGE : RENAME_NOREPLACE;
    if (renameat2(AT_FDCWD, hidden_.c_str(), AT_FDCWD, target_.c_str(), flags) != 0)
        throw Error(target_, "cannot move the finished folder into place: " + errno_text());
    // hidden_ now names the old folder (or nothing): the destructor removes it.
    if (!replace_) {
        if (slot_ >= 0) {
            g_temp_is_dir[slot_].store(false);
            unregister_temp(slot_);
        }
        hidden_.clear();
    }
}

} // namespace texkit
