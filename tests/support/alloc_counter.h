// Counts heap allocations made by this process while a counter is active, by replacing the global
// operator new/delete family and (outside sanitizer builds) interposing malloc and friends.
// Use a positive control (allocate inside a counter, expect >= 1) before trusting a zero.
#ifndef TRAJCAST_TESTS_SUPPORT_ALLOC_COUNTER_H_
#define TRAJCAST_TESTS_SUPPORT_ALLOC_COUNTER_H_

#include <cstdint>

namespace trajcast::testing {

// True when malloc/calloc/realloc are counted too (not under AddressSanitizer, which owns them).
bool MallocIsCounted();

class AllocationCounter {
 public:
  AllocationCounter();   // starts counting (counters nest)
  ~AllocationCounter();  // stops
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  uint64_t count() const;  // allocations since this counter started
 private:
  uint64_t start_;
};

}  // namespace trajcast::testing

#endif  // TRAJCAST_TESTS_SUPPORT_ALLOC_COUNTER_H_
