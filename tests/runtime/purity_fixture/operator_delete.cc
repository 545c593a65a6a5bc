// Source-check fixture (check_sources.cmake -DEACH=ON): operator delete called directly.
void F(void* p) { operator delete(p); }
