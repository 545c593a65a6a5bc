// Source-check fixture (check_sources.cmake -DEACH=ON): new[].
float* F(int n) { return new float[n]; }
