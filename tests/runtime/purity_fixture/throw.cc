// Source-check fixture (check_sources.cmake -DEACH=ON): throw.
int F(int n) { if (n < 0) throw n; return n; }
