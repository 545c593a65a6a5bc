// Source-check fixture (check_sources.cmake -DEACH=ON): a new-expression without initialiser.
struct S { int a; };
S* F() { return new S; }
