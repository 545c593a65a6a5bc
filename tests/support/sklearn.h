// The scikit-learn cross-checks' plumbing, shared by the train suites: whether /usr/bin/python3
// has sklearn, and matrices to and from CSV files at full double precision.
#ifndef TRAJCAST_TESTS_SUPPORT_SKLEARN_H_
#define TRAJCAST_TESTS_SUPPORT_SKLEARN_H_

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/skip.h"
#include "toolchain/train/dataset.h"

namespace trajcast::testing {

inline bool HaveSklearn() { return std::system("/usr/bin/python3 -c 'import sklearn' > /dev/null 2>&1") == 0; }

inline void WriteCsv(const std::string& path, const train::MatrixD& m) {
  std::ofstream o(path);
  o.precision(17);
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) o << (c ? "," : "") << m(r, c);
    o << "\n";
  }
}

inline train::MatrixD ReadCsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(in, line);) {
    std::stringstream ss(line);
    std::vector<double> row;
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  train::MatrixD m(static_cast<Eigen::Index>(rows.size()), rows.empty() ? 0 : static_cast<Eigen::Index>(rows[0].size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    for (size_t c = 0; c < rows[r].size(); ++c) m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
  }
  return m;
}

}  // namespace trajcast::testing

#endif  // TRAJCAST_TESTS_SUPPORT_SKLEARN_H_
