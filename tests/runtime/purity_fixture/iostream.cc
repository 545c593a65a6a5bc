// Source-check fixture (check_sources.cmake -DEACH=ON): a forbidden header.
#include <iostream>
