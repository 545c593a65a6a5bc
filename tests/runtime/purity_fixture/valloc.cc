// Source-check fixture (check_sources.cmake -DEACH=ON): valloc.
#include <stdlib.h>
void* F() { return valloc(4096); }
