// Source-check fixture (check_sources.cmake -DEACH=ON): strdup (allocates).
#include <string.h>
char* F(const char* s) { return strdup(s); }
