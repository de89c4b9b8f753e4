// Counts every heap allocation of the process: glibc's malloc family is replaced (glibc supports replacing
// malloc, https://www.gnu.org/software/libc/manual/html_node/Replacing-malloc.html), so operator new (which
// calls malloc) and Eigen's aligned_malloc (which calls malloc directly) are both seen.
// Include this header in exactly one translation unit of a test binary.
#pragma once

#include <atomic>
#include <cstddef>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* pointer);
}

namespace rmc::test {
inline std::atomic<long> g_heap_allocations{0};
// Per thread as well: middleware threads (DDS receive threads) allocate on their own; a test of the calling
// thread's hot path compares this one. Static TLS of the executable: reading it never allocates.
inline thread_local long t_heap_allocations = 0;
inline long heapAllocations() { return g_heap_allocations.load(std::memory_order_relaxed); }
inline long threadHeapAllocations() { return t_heap_allocations; }
}  // namespace rmc::test

extern "C" {
void* malloc(std::size_t size) {
  rmc::test::g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  ++rmc::test::t_heap_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  rmc::test::g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  ++rmc::test::t_heap_allocations;
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, std::size_t size) {
  rmc::test::g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  ++rmc::test::t_heap_allocations;
  return __libc_realloc(pointer, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  rmc::test::g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
  ++rmc::test::t_heap_allocations;
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) { return memalign(alignment, size); }
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  *out = memalign(alignment, size);
  return *out ? 0 : 12;   // ENOMEM
}
void free(void* pointer) { __libc_free(pointer); }
}
