// Source-check fixture (check_sources.cmake -DEACH=ON): another forbidden header.
#include <vector>
