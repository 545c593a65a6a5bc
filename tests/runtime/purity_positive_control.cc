// Positive control for check_symbols.cmake: references every symbol the runtime must not (the
// check with EXPECT=dirty fails unless it finds each one). Never linked into anything.
#include <malloc.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <chrono>
#include <cstddef>
#include <iostream>
#include <new>
#include <stdexcept>
#include <string>

struct PurityBase {
  virtual ~PurityBase() = default;
};
struct PurityDerived : PurityBase {};

namespace {
void* Thread(void*) { return nullptr; }
std::string Name(int n) { return std::to_string(n); }
[[gnu::noinline]] void ThrowIfNegative(int n) {
  if (n < 0) throw std::runtime_error("negative");  // __cxa_throw, __cxa_allocate_exception
}
}  // namespace

void* volatile g_purity_sink;

int PurityPositiveControl(int n, PurityBase* b, const char* s) {
  int* one = new int(n);                                         // operator new, operator delete
  int* many = new int[static_cast<size_t>(n)];                   // operator new[], operator delete[]
  g_purity_sink = ::operator new(16, std::align_val_t(64));      // aligned operator new
  ::operator delete(g_purity_sink, std::align_val_t(64));
  g_purity_sink = malloc(8);
  g_purity_sink = calloc(2, 8);
  g_purity_sink = realloc(g_purity_sink, 32);
  free(g_purity_sink);
  g_purity_sink = aligned_alloc(64, 128);
  void* p = nullptr;
  if (posix_memalign(&p, 64, 128) == 0) g_purity_sink = p;
  g_purity_sink = memalign(64, 128);
  g_purity_sink = valloc(4096);
  g_purity_sink = pvalloc(4096);
  g_purity_sink = strdup(s);
  g_purity_sink = strndup(s, 3);
  static const std::string kOnce = Name(n);                      // __cxa_guard_acquire
  if (dynamic_cast<PurityDerived*>(b) != nullptr) std::cerr << "derived\n";  // __dynamic_cast, typeinfo
  pthread_t t;
  pthread_create(&t, nullptr, Thread, nullptr);
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  const auto now = std::chrono::steady_clock::now();
  try {
    ThrowIfNegative(n);
  } catch (const std::exception& e) {                            // __gxx_personality_v0
    std::cerr << e.what() << "\n";
  }
  std::cout << kOnce << "\n";                                    // std::cout, ios_base, ostream
  const int r = *one + many[0] + static_cast<int>(now.time_since_epoch().count() & 1);
  delete one;
  delete[] many;
  return r;
}
