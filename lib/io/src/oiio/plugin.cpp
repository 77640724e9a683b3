#include "oiio/plugin.h"

#include <mutex>

#include <dlfcn.h>
#include <limits.h>
#include <unistd.h>

#include "texkit/core/error.h"
#include "texkit/core/parallel.h"

namespace texkit::plugin {

namespace {

Backend* g_backend = nullptr;
std::string g_error;

// The module's place: $TEXKIT_PLUGIN if set, else lib/texkit/ beside the
// executable's bin/ folder (the build tree and the install tree alike).
std::string module_path()
{
    if (const char* env = std::getenv("TEXKIT_PLUGIN"); env && *env)
        return env;
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0)
        return "libtexkit-oiio.so";
    std::string dir(exe, std::size_t(n));
    dir = dir.substr(0, dir.rfind('/'));
    return dir + "/../lib/texkit/libtexkit-oiio.so";
}

void load()
{
    std::string path = module_path();
    void* h          = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char* e = dlerror();
        g_error       = e ? e : path + ": cannot load";
        return;
    }
    auto entry = reinterpret_cast<Backend* (*)()>(dlsym(h, "texkit_oiio_backend"));
    if (!entry) {
        g_error = path + ": no texkit_oiio_backend";
        return;
    }
    g_backend = entry();
    g_backend->set_threads(threads());
}

} // namespace

Backend& oiio(const std::string& why)
{
    static std::once_flag once;
    std::call_once(once, load);
    if (!g_backend)
        throw Error(why, "needs texkit's OpenImageIO module, which did not load (" + g_error
                             + "); reinstall texkit, or set TEXKIT_PLUGIN to its path");
    return *g_backend;
}

} // namespace texkit::plugin
