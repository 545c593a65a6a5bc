// Source-check fixture (check_sources.cmake -DEACH=ON): try.
int G(int);
int F(int n) { try { return G(n); } catch (...) { return 0; } }
