// Source-check fixture (check_sources.cmake -DEACH=ON): posix_memalign.
#include <stdlib.h>
void* F() { void* p = 0; return posix_memalign(&p, 64, 128) == 0 ? p : 0; }
