#pragma once

// Live heap bytes of a test or benchmark executable (issue 5: what a loaded model holds). Include in exactly ONE
// translation unit of the executable; read LiveHeapBytes() before and after what is measured. Single-threaded use.
//
// Normal build: malloc/calloc/realloc/free are replaced here by wrappers around glibc's __libc_* functions that
// keep the sum of malloc_usable_size over live blocks (what the process really holds; operator new and Eigen's
// aligned allocation end in malloc). Under AddressSanitizer that interposition would fight ASan's allocator, so
// the sanitizer's malloc/free hooks keep the count instead; their sizes are the requested ones (ASan keeps no
// slack), at most malloc_usable_size, so an upper bound measured in one build holds in the other.

#include <malloc.h>

#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#define GAITSYNTH_LIVE_HEAP_COUNTER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GAITSYNTH_LIVE_HEAP_COUNTER_ASAN 1
#endif
#endif

namespace gaitsynth::testing {
inline long g_live_heap_bytes = 0;
inline long LiveHeapBytes() { return g_live_heap_bytes; }
}  // namespace gaitsynth::testing

#if defined(GAITSYNTH_LIVE_HEAP_COUNTER_ASAN)

// declared as in <sanitizer/allocator_interface.h>, which gcc does not ship
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
extern "C" std::size_t __sanitizer_get_allocated_size(const volatile void* p);
namespace gaitsynth::testing {
inline void OnLiveHeapMalloc(const volatile void*, std::size_t size) { g_live_heap_bytes += static_cast<long>(size); }
// ASan runs the free hook before it releases the block, so its size is still known
inline void OnLiveHeapFree(const volatile void* p) {
  g_live_heap_bytes -= static_cast<long>(__sanitizer_get_allocated_size(p));
}
inline const int g_live_heap_hooks = __sanitizer_install_malloc_and_free_hooks(&OnLiveHeapMalloc, &OnLiveHeapFree);
}  // namespace gaitsynth::testing

#else

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) {
  void* p = __libc_malloc(size);
  if (p != nullptr) gaitsynth::testing::g_live_heap_bytes += static_cast<long>(malloc_usable_size(p));
  return p;
}
void* calloc(std::size_t n, std::size_t size) {
  void* p = __libc_calloc(n, size);
  if (p != nullptr) gaitsynth::testing::g_live_heap_bytes += static_cast<long>(malloc_usable_size(p));
  return p;
}
void* realloc(void* p, std::size_t size) {
  if (p != nullptr) gaitsynth::testing::g_live_heap_bytes -= static_cast<long>(malloc_usable_size(p));
  void* q = __libc_realloc(p, size);
  if (q != nullptr) gaitsynth::testing::g_live_heap_bytes += static_cast<long>(malloc_usable_size(q));
  return q;
}
void free(void* p) {
  if (p != nullptr) gaitsynth::testing::g_live_heap_bytes -= static_cast<long>(malloc_usable_size(p));
  __libc_free(p);
}
}

#endif
