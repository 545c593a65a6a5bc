// Source-check fixture (check_sources.cmake -DEACH=ON): std::calloc.
#include <cstdlib>
void* F() { return std::calloc(4, 4); }
