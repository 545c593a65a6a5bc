// See alloc_counter.h for what is counted and why two methods exist.
#include "host/alloc_counter.h"

#include <malloc.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TRAJCAST_SANITIZER_ALLOCATOR 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define TRAJCAST_SANITIZER_ALLOCATOR 1
#endif
#endif

namespace {
std::atomic<uint64_t> g_operator_new{0};
std::atomic<uint64_t> g_c_alloc{0};

inline void CountNew() { g_operator_new.fetch_add(1, std::memory_order_relaxed); }
inline void CountC() { g_c_alloc.fetch_add(1, std::memory_order_relaxed); }
}  // namespace

#if defined(TRAJCAST_SANITIZER_ALLOCATOR)
// ---- sanitizer builds: the sanitizer's allocator calls this hook for every allocation ----
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void MallocHook(const volatile void*, size_t) { CountC(); }
void FreeHook(const volatile void*) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(MallocHook, FreeHook);
}  // namespace
#else
// ---- glibc builds: replace operator new and interpose the C allocator ----
extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* p, size_t size);
void __libc_free(void* p);
void* __libc_memalign(size_t alignment, size_t size);
void* __libc_valloc(size_t size);
void* __libc_pvalloc(size_t size);
}

namespace {
void* NewImpl(size_t size, size_t alignment, bool nothrow) {
  CountNew();
  if (size == 0) size = 1;
  for (;;) {
    void* p = alignment <= __STDCPP_DEFAULT_NEW_ALIGNMENT__ ? __libc_malloc(size)
                                                      : __libc_memalign(alignment, size);
    if (p != nullptr) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) {
      if (nothrow) return nullptr;
      throw std::bad_alloc();
    }
    handler();
  }
}
}  // namespace

void* operator new(size_t n) { return NewImpl(n, 0, false); }
void* operator new[](size_t n) { return NewImpl(n, 0, false); }
void* operator new(size_t n, const std::nothrow_t&) noexcept { return NewImpl(n, 0, true); }
void* operator new[](size_t n, const std::nothrow_t&) noexcept { return NewImpl(n, 0, true); }
void* operator new(size_t n, std::align_val_t a) { return NewImpl(n, static_cast<size_t>(a), false); }
void* operator new[](size_t n, std::align_val_t a) { return NewImpl(n, static_cast<size_t>(a), false); }
void* operator new(size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return NewImpl(n, static_cast<size_t>(a), true);
}
void* operator new[](size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return NewImpl(n, static_cast<size_t>(a), true);
}
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t) noexcept { __libc_free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { __libc_free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { __libc_free(p); }

// glibc supports replacing its allocator by interposition when all of these are provided
// (glibc manual, "Replacing malloc"); they forward to the same glibc allocator, so memory from
// any entry point may be released through any other.
extern "C" {
void* malloc(size_t size) noexcept {
  CountC();
  return __libc_malloc(size);
}
void* calloc(size_t count, size_t size) noexcept {
  CountC();
  return __libc_calloc(count, size);
}
void* realloc(void* p, size_t size) noexcept {
  if (size != 0 || p == nullptr) CountC();
  return __libc_realloc(p, size);
}
void free(void* p) noexcept { __libc_free(p); }
void* memalign(size_t alignment, size_t size) noexcept {
  CountC();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) noexcept {
  CountC();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) noexcept {
  CountC();
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(size_t size) noexcept {
  CountC();
  return __libc_valloc(size);
}
void* pvalloc(size_t size) noexcept {
  CountC();
  return __libc_pvalloc(size);
}
}  // extern "C"
#endif

namespace trajcast::host {

AllocationCounts CurrentAllocations() {
  AllocationCounts c;
  c.operator_new = g_operator_new.load(std::memory_order_relaxed);
  c.c_alloc = g_c_alloc.load(std::memory_order_relaxed);
  return c;
}

const char* AllocationCounterMethod() {
#if defined(TRAJCAST_SANITIZER_ALLOCATOR)
  return g_hooks_installed != 0 ? "sanitizer malloc hook" : "sanitizer malloc hook (not installed)";
#else
  return "operator new replacement + glibc malloc interposition";
#endif
}

namespace {
// Volatile sinks stop the compiler from eliding the allocations below (new/delete and
// malloc/free pairs may legally be removed when their results are unused).
void* volatile g_sink = nullptr;
char* volatile g_char_sink = nullptr;

bool Counted(const AllocationCounts& before) { return CurrentAllocations().total() > before.total(); }
}  // namespace

bool AllocationCounterSelfTest() {
  bool ok = true;
  // Each entry point on its own: a counter that misses one would "prove" zero allocations for
  // code that uses it.
  AllocationCounts before = CurrentAllocations();
  g_sink = new int(7);
  ok = ok && Counted(before);
  delete static_cast<int*>(g_sink);

  before = CurrentAllocations();
  g_sink = new int[16];
  ok = ok && Counted(before);
  delete[] static_cast<int*>(g_sink);

  before = CurrentAllocations();
  g_sink = ::operator new(40);
  ok = ok && Counted(before);
  ::operator delete(g_sink);

  before = CurrentAllocations();
  g_sink = ::operator new(64, std::align_val_t(64));
  ok = ok && Counted(before);
  ::operator delete(g_sink, std::align_val_t(64));

  before = CurrentAllocations();
  g_sink = ::operator new[](48, std::nothrow);
  ok = ok && Counted(before);
  ::operator delete[](g_sink);

  before = CurrentAllocations();
  g_sink = std::malloc(24);
  ok = ok && Counted(before);
  std::free(g_sink);

  before = CurrentAllocations();
  g_sink = std::calloc(3, 8);
  ok = ok && Counted(before);
  before = CurrentAllocations();
  g_sink = std::realloc(g_sink, 4096);
  ok = ok && Counted(before);
  std::free(g_sink);

  before = CurrentAllocations();
  g_sink = std::aligned_alloc(64, 128);
  ok = ok && Counted(before);
  std::free(g_sink);

  before = CurrentAllocations();
  void* p = nullptr;
  ok = ok && posix_memalign(&p, 64, 128) == 0;
  g_sink = p;
  ok = ok && Counted(before);
  std::free(g_sink);

  before = CurrentAllocations();
  g_sink = ::memalign(64, 128);
  ok = ok && Counted(before);
  std::free(g_sink);

  before = CurrentAllocations();
  g_char_sink = ::strdup("allocation counter positive control");  // libc allocates internally
  ok = ok && Counted(before);
  std::free(g_char_sink);

  before = CurrentAllocations();
  {
    std::vector<double> v;
    v.push_back(1.0);  // libstdc++'s allocator, through operator new
    g_sink = v.data();
  }
  ok = ok && Counted(before);
  g_sink = nullptr;
  return ok;
}

}  // namespace trajcast::host
