// What must never happen, checked: TEXKIT_CHECK(condition, what) throws
// texkit::InternalError naming the file and line when the condition fails
// (a texkit bug, never bad input: that is texkit::Error). The tools report
// it and exit 1; nothing aborts.
#pragma once

#include <stdexcept>
#include <string>

namespace texkit {

class InternalError : public std::logic_error {
public:
    InternalError(const char* file, int line, const std::string& what)
        : std::logic_error("internal error at " + base(file) + ":" + std::to_string(line) + ": "
                           + what + " (a texkit bug: please report it)")
    {}

private:
    // The file's name alone (__FILE__ holds the build's path).
    static std::string base(const std::string& path)
    {
        return path.substr(path.find_last_of('/') + 1);
    }
};

} // namespace texkit

#define TEXKIT_CHECK(condition, what)                                                          \
    do {                                                                                       \
        if (!(condition))                                                                      \
            throw ::texkit::InternalError(__FILE__, __LINE__, (what));                         \
    } while (false)
