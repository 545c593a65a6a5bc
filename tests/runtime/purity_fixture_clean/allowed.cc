// Source-check fixture that must pass (check_sources.cmake without EACH): what looks like the heap
// but is not. "new int[3]" and malloc(1) in a comment; placement new on caller memory.
#include <cstddef>
#include <new>

struct Pool {
  int release(int slot) { return slot; }
  int free_slots = 0;  // a name that starts with "free"
};
struct S { int a; };

const char* Message() { return "a new id takes a free slot; malloc(3) and new int[2] are text"; }
char Quote() { return '"'; }

int Use(unsigned char* storage, Pool& pool, std::size_t new_size) {
  S* s = new (storage) S{};  // placement new: the caller's memory
  int renew = pool.release(3) + pool.free_slots;
  return s->a + renew + static_cast<int>(new_size);
}
