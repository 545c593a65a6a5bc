// Source-check fixture (check_sources.cmake -DEACH=ON): aligned_alloc.
#include <cstdlib>
void* F() { return std::aligned_alloc(64, 128); }
