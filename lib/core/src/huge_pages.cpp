// Large blocks in transparent huge pages. A 4096x2048 HDRI's environment,
// its GGX tree and exact-irradiance tables are about a gigabyte touched
// once, page by page: in 4 KiB pages that is a quarter of a million page
// faults, a third of the time the tree's build takes (perf: the kernel's
// fault and page-clearing paths). Debian's kernels give huge pages only to
// memory that asks (transparent_hugepage "madvise"), so the program's
// operator new asks for every block of 8 MiB or more: 2 MiB-aligned, and
// madvise(MADV_HUGEPAGE). Smaller blocks are plain malloc; every block is
// freed by free(), as the library's own operator delete does. Measured on
// the 4096x2048 forest HDRI (2-core EPYC): reading it and building the
// tree 1.4-1.6 -> 0.7-1.0 s; a 256^2 GGX chain 4.74 -> 4.2 s.
// (Left out under AddressSanitizer, whose own operator new checks more.)
#if !defined(__SANITIZE_ADDRESS__)

#include <cstdlib>
#include <new>

#include <sys/mman.h>

namespace {

constexpr std::size_t huge_threshold = std::size_t(8) << 20;
constexpr std::size_t huge_page      = std::size_t(2) << 20;

void* allocate(std::size_t n)
{
    if (n >= huge_threshold) {
        void* p = nullptr;
        if (posix_memalign(&p, huge_page, n) == 0) {
            madvise(p, n, MADV_HUGEPAGE); // a hint: no huge pages is no error
            return p;
        }
        throw std::bad_alloc();
    }
    if (void* p = std::malloc(n ? n : 1))
        return p;
    throw std::bad_alloc();
}

} // namespace

void* operator new(std::size_t n)
{
    return allocate(n);
}
void* operator new[](std::size_t n)
{
    return allocate(n);
}
void operator delete(void* p) noexcept
{
    std::free(p);
}
void operator delete[](void* p) noexcept
{
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept
{
    std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept
{
    std::free(p);
}

#endif
