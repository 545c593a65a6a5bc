// Source-check fixture (check_sources.cmake -DEACH=ON): nothrow new.
#include <new>
int* F() { return new (std::nothrow) int; }
