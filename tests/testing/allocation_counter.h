#pragma once

// Counts every heap allocation of a test executable: the C allocator (which Eigen uses) and global operator
// new/delete. Include in exactly ONE translation unit of a test executable (each tests/**/*_test.cc is its own
// executable), then measure with AllocationsDuring(f).
//
// Normal build: malloc/calloc/realloc/posix_memalign/aligned_alloc and operator new/delete are replaced here,
// forwarding to glibc. Under AddressSanitizer (GAITSYNTH_SANITIZE=ON) that interposition would fight ASan's own
// allocator, so the counter is fed by the sanitizer's malloc hook instead
// (__sanitizer_install_malloc_and_free_hooks), which ASan calls for every allocation of the process: the C
// allocator and operator new alike. Either way the same tests count, none is skipped.

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define GAITSYNTH_ALLOCATION_COUNTER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GAITSYNTH_ALLOCATION_COUNTER_ASAN 1
#endif
#endif

#if defined(GAITSYNTH_ALLOCATION_COUNTER_ASAN)
// declared as in <sanitizer/allocator_interface.h>, which gcc does not ship (clang's compiler-rt does); both
// ASan runtimes export it
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
#endif

namespace gaitsynth::testing {
inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};
inline void Count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace gaitsynth::testing

#if defined(GAITSYNTH_ALLOCATION_COUNTER_ASAN)

namespace gaitsynth::testing {
// the sanitizer calls this after every allocation (malloc, calloc, realloc, memalign, operator new)
inline void CountHook(const volatile void*, std::size_t) { Count(); }
inline void IgnoreFree(const volatile void*) {}
// installed before main; a failed install (more than 5 hook sets) would make the negative controls fail
inline const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(&CountHook, &IgnoreFree);
}  // namespace gaitsynth::testing

#else

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);
}

// the C allocator
extern "C" void* malloc(std::size_t size) {
  gaitsynth::testing::Count();
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
  gaitsynth::testing::Count();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t size) {
  gaitsynth::testing::Count();
  return __libc_realloc(p, size);
}
extern "C" void free(void* p) { __libc_free(p); }
extern "C" int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  gaitsynth::testing::Count();
  *out = __libc_memalign(alignment, size);
  return *out == nullptr ? 12 : 0;
}
extern "C" void* aligned_alloc(std::size_t alignment, std::size_t size) {
  gaitsynth::testing::Count();
  return __libc_memalign(alignment, size);
}

// C++ allocations
void* operator new(std::size_t size) {
  gaitsynth::testing::Count();
  void* p = __libc_malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t a) {
  gaitsynth::testing::Count();
  void* p = __libc_memalign(static_cast<std::size_t>(a), size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size, std::align_val_t a) { return operator new(size, a); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }

#endif

namespace gaitsynth::testing {

// True when the counter runs on the sanitizer's hooks (GAITSYNTH_SANITIZE=ON builds).
inline constexpr bool kCountsThroughSanitizerHooks =
#if defined(GAITSYNTH_ALLOCATION_COUNTER_ASAN)
    true;
#else
    false;
#endif

// Counts the allocations made while `f` runs.
template <class F>
inline
long AllocationsDuring(F&& f) {
  g_allocations.store(0);
  g_counting.store(true);
  f();
  g_counting.store(false);
  return g_allocations.load();
}

}  // namespace gaitsynth::testing
