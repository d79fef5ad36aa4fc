#pragma once

// A counting allocator: every heap allocation of the process (malloc and friends of glibc, and the
// global operator new/delete), counted per process and per thread with a relaxed atomic increment
// and a thread-local one. Include this header in exactly ONE translation unit of an executable:
// it defines the allocation functions. The benchmarks (palm/bench/measure.h) count the
// allocations of each measured call with it; the node executables (palm_runtime_alloc_count) count
// those of each cycle (node::Runtime reads them through palm_alloc_thread_count()).

#include <malloc.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace palm::core::alloc {

inline std::atomic<std::uint64_t> g_process{0};
// Zero-initialised, in the executable's static TLS: reading it allocates nothing, so it is safe
// inside malloc itself.
inline thread_local std::uint64_t t_thread = 0;

inline void Note() {
  g_process.fetch_add(1, std::memory_order_relaxed);
  ++t_thread;
}
/// Allocations of the whole process so far.
inline std::uint64_t Process() {
  return g_process.load(std::memory_order_relaxed);
}
/// Allocations of the calling thread so far.
inline std::uint64_t Thread() {
  return t_thread;
}

}  // namespace palm::core::alloc

// malloc, calloc, realloc and the aligned variants are interposed (glibc: the executable's
// definitions win over libc's for every shared library too, so C libraries such as NLopt are
// counted), and operator new/delete go through them. Every successful allocation counts once.

// Under a sanitizer (which brings its own allocator) malloc is left alone and only operator new
// counts: C libraries' allocations are then not seen.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
#define PALM_ALLOC_COUNT_NEW_ONLY 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer) || __has_feature(address_sanitizer)
#define PALM_ALLOC_COUNT_NEW_ONLY 1
#else
#define PALM_ALLOC_COUNT_NEW_ONLY 0
#endif
#else
#define PALM_ALLOC_COUNT_NEW_ONLY 0
#endif

#if !PALM_ALLOC_COUNT_NEW_ONLY
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) noexcept {
  palm::core::alloc::Note();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  palm::core::alloc::Note();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  palm::core::alloc::Note();
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  palm::core::alloc::Note();
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  palm::core::alloc::Note();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return 22;  // EINVAL
  palm::core::alloc::Note();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) noexcept {
  __libc_free(p);
}
}
#endif

// GCC inlines these into callers and then sees malloc'd memory reach free() through operator
// delete, a false -Wmismatched-new-delete (the pair below is consistent by construction).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
  if (PALM_ALLOC_COUNT_NEW_ONLY) palm::core::alloc::Note();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return ::operator new(size);
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t align) {
  if (PALM_ALLOC_COUNT_NEW_ONLY) palm::core::alloc::Note();
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = memalign(a, size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return ::operator new(size, align);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
