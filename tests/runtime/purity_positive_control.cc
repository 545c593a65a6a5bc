// Positive control for check_symbols.cmake: uses everything the runtime must not.
#include <iostream>
#include <stdexcept>
#include <vector>

int PurityPositiveControl(int n) {
  std::vector<int> v(static_cast<size_t>(n));
  if (n < 0) throw std::runtime_error("negative");
  std::cout << v.size() << "\n";
  return static_cast<int>(v.size());
}
