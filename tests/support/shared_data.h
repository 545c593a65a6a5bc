// Where the real data of ../shared/data lives, and how a test skips when it is absent.
#ifndef TRAJCAST_TESTS_SUPPORT_SHARED_DATA_H_
#define TRAJCAST_TESTS_SUPPORT_SHARED_DATA_H_

#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "tests/support/skip.h"

namespace trajcast::testing {

// Absolute path of a file under ../shared/data, or "" when it is not on this machine.
inline std::string SharedDataPath(const std::string& relative) {
  const std::filesystem::path p = std::filesystem::path(TRAJCAST_SHARED_DATA_DIR) / relative;
  return std::filesystem::exists(p) ? p.string() : std::string();
}

}  // namespace trajcast::testing

// Skips the rest of the test case (reported as skipped: tests/support/skip.h) when a shared data
// file is missing.
#define TRAJCAST_REQUIRE_SHARED_DATA(var, relative)                                          \
  const std::string var = ::trajcast::testing::SharedDataPath(relative);                   \
  if (var.empty()) {                                                                        \
    TRAJCAST_SKIP(std::string("data:") + (relative),                                        \
                  "../shared/data/" << relative << " is not on this machine");              \
  }

#endif  // TRAJCAST_TESTS_SUPPORT_SHARED_DATA_H_
