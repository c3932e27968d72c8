// Large tables on transparent huge pages. A fit's tables (the translucent set-up's: 157 MiB at
// 256x256, 2.5 GiB at 1024x1024) are written once, and the first write of each 4 KiB page is a
// page fault: about 8 us each in the virtual machine measured (docs/performance-history.md,
// session 20), 0.5 GB/s, serial where a table is zero-filled or resized on one thread. Allocations of at
// least kHugePage bytes are aligned to 2 MiB and marked MADV_HUGEPAGE, so that where the kernel's
// transparent huge pages are in `madvise` mode (as on that machine) a fault maps 2 MiB; in
// `always` mode it changes nothing, in `never` mode the advice is ignored.
// Only the page size changes: the contents, and every result, are the same.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>
#include <type_traits>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace matfit {

inline constexpr std::size_t kHugePage = std::size_t{2} << 20;

// Raw memory of at least `bytes`: huge-page aligned and advised from kHugePage up, else operator new.
inline void* allocate_large(std::size_t bytes) {
    if (bytes < kHugePage) return ::operator new(bytes);
    const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* p = std::aligned_alloc(kHugePage, rounded);
    if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    ::madvise(p, rounded, MADV_HUGEPAGE);  // advice only: a kernel without it leaves 4 KiB pages
#endif
    return p;
}

inline void free_large(void* p, std::size_t bytes) noexcept {
    if (bytes < kHugePage)
        ::operator delete(p);
    else
        std::free(p);
}

// A std::allocator that puts large arrays on huge pages (allocate_large). Stateless: any two
// compare equal. With kValueInit false, resize() leaves new elements uninitialised (default
// initialisation), so that a table written in parallel has its pages first touched in parallel.
template <class T, bool kValueInit = true>
struct HugePageAllocator {
    using value_type = T;
    template <class U>
    struct rebind {
        using other = HugePageAllocator<U, kValueInit>;
    };
    HugePageAllocator() = default;
    template <class U>
    HugePageAllocator(const HugePageAllocator<U, kValueInit>&) noexcept {}
    T* allocate(std::size_t n) {
        if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
        return static_cast<T*>(allocate_large(n * sizeof(T)));
    }
    void deallocate(T* p, std::size_t n) noexcept { free_large(p, n * sizeof(T)); }
    // Without arguments only (a value or a copy is constructed as usual).
    template <class U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
        if constexpr (kValueInit)
            ::new (static_cast<void*>(p)) U();
        else
            ::new (static_cast<void*>(p)) U;
    }
    template <class U>
    bool operator==(const HugePageAllocator<U, kValueInit>&) const noexcept {
        return true;
    }
};

// A vector for a large table.
template <class T>
using LargeVector = std::vector<T, HugePageAllocator<T>>;
// The same, whose resize() leaves the new elements uninitialised: for a table whose every element
// is written before it is read.
template <class T>
using LargeBuffer = std::vector<T, HugePageAllocator<T, false>>;

}  // namespace matfit
