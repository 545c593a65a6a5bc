#include "tests/support/alloc_counter.h"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define TRAJCAST_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TRAJCAST_COUNT_MALLOC 0
#endif
#endif
#ifndef TRAJCAST_COUNT_MALLOC
#define TRAJCAST_COUNT_MALLOC 1
#endif

namespace {
std::atomic<uint64_t> g_allocations{0};
std::atomic<int> g_active{0};
inline void Note() {
  if (g_active.load(std::memory_order_relaxed) > 0) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if TRAJCAST_COUNT_MALLOC
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* malloc(size_t n) {
  Note();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  Note();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  Note();
  return __libc_realloc(p, n);
}
}
#endif

// operator new is counted here, then served by malloc (which, when interposed, must not count
// the same allocation twice: the new-path calls __libc_malloc directly).
namespace {
void* Allocate(size_t n) {
  Note();
#if TRAJCAST_COUNT_MALLOC
  void* p = __libc_malloc(n == 0 ? 1 : n);
#else
  void* p = std::malloc(n == 0 ? 1 : n);
#endif
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(size_t n) { return Allocate(n); }
void* operator new[](size_t n) { return Allocate(n); }
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  try {
    return Allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }

namespace trajcast::testing {

bool MallocIsCounted() { return TRAJCAST_COUNT_MALLOC != 0; }

AllocationCounter::AllocationCounter() : start_(g_allocations.load()) { g_active.fetch_add(1); }
AllocationCounter::~AllocationCounter() { g_active.fetch_sub(1); }
uint64_t AllocationCounter::count() const { return g_allocations.load() - start_; }

}  // namespace trajcast::testing
