// Large blocks in transparent huge pages, the library's one mechanism for
// them: allocate_large() below, used by the pixel buffers' allocator
// (image.h) and by the program's operator new for its large blocks.
//
// Why: a 4096x2048 HDRI's environment, its GGX tree and exact-irradiance
// tables are about a gigabyte touched once, page by page: in 4 KiB pages
// that is a quarter of a million page faults, a third of the time the
// tree's build takes (perf: the kernel's fault and page-clearing paths);
// first touch of a 4 KiB page costs ~10 us, of a 2 MiB huge page about the
// same for 512 times the bytes (a 3 MiB cube face took 8 ms to fill).
// Debian's kernels give huge pages only to memory that asks
// (transparent_hugepage "madvise"), so large blocks ask: 2 MiB-aligned,
// rounded up to whole huge pages, madvise(MADV_HUGEPAGE). Measured on the
// 4096x2048 forest HDRI (2-core EPYC): reading it and building the tree
// 1.4-1.6 -> 0.7-1.0 s; a 256^2 GGX chain 4.74 -> 4.2 s.
//
// Pixel buffers take huge pages from 1 MiB (a buffer that size is filled
// at once, often by several threads); other blocks from 8 MiB (a vector
// that grows by doubling would waste up to half a huge page at each step
// below that). Every block, either way, is freed by free().
#include <cstdlib>
#include <new>

#include <sys/mman.h>

#include "texkit/core/image.h"

namespace texkit {

namespace {

constexpr std::size_t huge_page = std::size_t(2) << 20;

} // namespace

void* allocate_large(std::size_t bytes)
{
    void* p = nullptr;
    if (bytes >= huge_page / 2) {
        const std::size_t rounded = (bytes + huge_page - 1) / huge_page * huge_page;
        if (posix_memalign(&p, huge_page, rounded) != 0)
            throw std::bad_alloc();
        madvise(p, rounded, MADV_HUGEPAGE); // a hint: no huge pages is no error
        return p;
    }
    p = std::malloc(bytes ? bytes : 1);
    if (!p)
        throw std::bad_alloc();
    return p;
}

} // namespace texkit

// The program's operator new: blocks of 8 MiB and more through
// allocate_large. Left out under AddressSanitizer, whose own operator new
// checks more (and whose nothrow new, which libFuzzer uses, would be freed
// here): GCC says so by __SANITIZE_ADDRESS__, clang by __has_feature. (This
// file is always linked now, for allocate_large: before, under clang's
// ASan nothing pulled it out of the archive.)
#if defined(__SANITIZE_ADDRESS__)
#define TEXKIT_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TEXKIT_ADDRESS_SANITIZER 1
#endif
#endif
#if !defined(TEXKIT_ADDRESS_SANITIZER)

namespace {

void* allocate(std::size_t n)
{
    if (n >= std::size_t(8) << 20)
        return texkit::allocate_large(n);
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
