// valgrind_replay.sh's positive control: with the replay's memcheck options this program must make
// valgrind exit with --error-exitcode (a heap read past the end of a block, a definite leak), so
// a memcheck run that cannot fail is caught. Outside valgrind it exits 0 (the bad read is of a
// byte inside malloc's rounding and the leak is harmless).
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>

char* volatile g_escape;  // the compiler cannot drop an allocation whose pointer escapes here

volatile std::size_t g_size = 13;  // opaque to the compiler, so it cannot see the bad read

int main() {
  const std::size_t n = g_size;
  char* block = static_cast<char*>(std::malloc(n));
  std::memset(block, 1, n);
  volatile char past_end = block[n];  // invalid read of size 1
  char* leaked = static_cast<char*>(std::malloc(64));
  std::memset(leaked, past_end, 64);
  g_escape = leaked;
  std::printf("%d\n", g_escape[3]);
  g_escape = nullptr;  // definitely lost
  std::free(block);
  return 0;
}
