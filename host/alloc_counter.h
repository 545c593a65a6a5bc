// Heap-allocation counter for host processes (the firmware simulator, the runtime's tests): proves
// that code under test (the runtime after Forecaster::Init, or Init itself) never touches the heap.
// One counter for the whole project, with one positive control (AllocationCounterSelfTest).
//
// How it counts (chosen at compile time, see alloc_counter.cc):
//  - normal builds (glibc): every global operator new / new[] (all sized, aligned and nothrow
//    forms) is replaced and counted, and the C allocator (malloc, calloc, realloc, free,
//    posix_memalign, aligned_alloc, memalign, valloc, pvalloc) is interposed by ELF symbol
//    interposition and forwarded to glibc's __libc_* entry points. Calls from shared libraries
//    (libstdc++, libc's own strdup/fopen, ...) are counted too, because the executable's
//    definitions win symbol resolution.
//  - AddressSanitizer builds: ASan owns malloc and operator new, so nothing is replaced; the
//    sanitizer's malloc hook (__sanitizer_install_malloc_and_free_hooks) counts every allocation.
// Counters are process-wide relaxed atomics, always on; callers take a snapshot before and after
// the window they care about. Linking this object into an executable (referencing any function
// below pulls it in from the static library) is what activates the replacement.
#ifndef TRAJCAST_HOST_ALLOC_COUNTER_H_
#define TRAJCAST_HOST_ALLOC_COUNTER_H_

#include <cstdint>

namespace trajcast::host {

struct AllocationCounts {
  uint64_t operator_new = 0;  // global operator new / new[] calls (0 under ASan: see above)
  uint64_t c_alloc = 0;       // malloc-family calls that allocate (realloc counts once)
  uint64_t total() const { return operator_new + c_alloc; }
};

// A snapshot of the process-wide counters.
AllocationCounts CurrentAllocations();

// Allocations between two snapshots.
inline uint64_t AllocationsBetween(const AllocationCounts& before, const AllocationCounts& after) {
  return after.total() - before.total();
}

// "operator new replacement + glibc malloc interposition" or "sanitizer malloc hook".
const char* AllocationCounterMethod();

// Positive control: one allocation through each entry point (new, new[], ::operator new, aligned
// and nothrow operator new[], malloc, calloc, realloc, aligned_alloc, posix_memalign, memalign,
// strdup's libc-internal malloc, a std::vector growth); true when every one of them was counted.
// Without it, a counter that silently counts nothing would "prove" zero allocations.
bool AllocationCounterSelfTest();

// Scoped view for tests: allocations made since construction, process-wide.
class ScopedAllocationCount {
 public:
  ScopedAllocationCount() : start_(CurrentAllocations()) {}
  uint64_t count() const { return AllocationsBetween(start_, CurrentAllocations()); }

 private:
  AllocationCounts start_;
};

}  // namespace trajcast::host

#endif  // TRAJCAST_HOST_ALLOC_COUNTER_H_
