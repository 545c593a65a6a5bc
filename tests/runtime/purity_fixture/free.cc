// Source-check fixture (check_sources.cmake -DEACH=ON): free.
#include <cstdlib>
void F(void* p) { free(p); }
