// Source-check fixture (check_sources.cmake -DEACH=ON): a new-expression.
int* F() { return new int(7); }
