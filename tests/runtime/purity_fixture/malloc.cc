// Source-check fixture (check_sources.cmake -DEACH=ON): malloc.
#include <cstdlib>
void* F() { return malloc(16); }
