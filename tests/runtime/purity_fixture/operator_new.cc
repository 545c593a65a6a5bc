// Source-check fixture (check_sources.cmake -DEACH=ON): ::operator new called directly.
#include <cstddef>
void* F(std::size_t n) { return ::operator new(n); }
