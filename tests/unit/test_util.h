// Helpers shared by the unit tests.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>

#include <unistd.h>

#include "texkit/core/image.h"

namespace texkit_test {

// A fresh temporary folder, removed with its files at the end of the test.
class TempDir {
public:
    TempDir()
    {
        const char* base = std::getenv("TMPDIR");
        std::string t    = std::string(base && *base ? base : "/tmp") + "/texkit-test-XXXXXX";
        path_            = t;
        if (!mkdtemp(path_.data()))
            std::abort();
    }
    ~TempDir() { std::system(("rm -rf '" + path_ + "'").c_str()); }
    std::string file(const std::string& name) const { return path_ + "/" + name; }
    const std::string& path() const { return path_; }

private:
    std::string path_;
};

// Deterministic pseudo-random values in [0, 1) (xorshift), so tests repeat.
inline texkit::Image random_image(int w, int h, int c, uint32_t seed = 1)
{
    texkit::Image img(w, h, c);
    uint32_t s = seed * 2654435761u + 1;
    for (float& v : img.pixels) {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        v = float(s % 1000000u) / 1000000.0f;
    }
    return img;
}

inline texkit::Image constant_image(int w, int h, int c, float value)
{
    texkit::Image img(w, h, c);
    for (float& v : img.pixels)
        v = value;
    return img;
}

} // namespace texkit_test
