// Source-check fixture (check_sources.cmake -DEACH=ON): realloc.
#include <cstdlib>
void* F(void* p) { return realloc(p, 32); }
