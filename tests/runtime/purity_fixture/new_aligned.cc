// Source-check fixture (check_sources.cmake -DEACH=ON): aligned new.
#include <new>
void* F() { return new (std::align_val_t(64)) double[8]; }
