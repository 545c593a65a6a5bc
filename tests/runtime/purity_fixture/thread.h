// Source-check fixture (check_sources.cmake -DEACH=ON): a forbidden header in C.
#include <thread>
