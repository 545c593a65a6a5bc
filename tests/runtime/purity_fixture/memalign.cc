// Source-check fixture (check_sources.cmake -DEACH=ON): memalign.
#include <malloc.h>
void* F() { return memalign(64, 128); }
