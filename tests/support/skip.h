// How a doctest case says it did not run. doctest has no skip of its own at run time, so:
//   TRAJCAST_SKIP("torch", "why") in a TEST_CASE prints
//     SKIPPED (needs torch): why
//   and returns. tests/support/doctest_main.cc exits with kSkipExitCode (77) when every case it
//   ran skipped and none failed; CTest runs one case per process (doctest_discover_tests) with
//   SKIP_RETURN_CODE 77 (tests/CMakeLists.txt), so the case is reported as skipped, not passed.
// The requirement is one of the names scripts/check-skips knows how to look for itself:
//   torch, sklearn, onnx (importable by /usr/bin/python3), browser (Chromium, node, puppeteer-core),
//   onnxruntime (node, tests/onnx/node_modules/onnxruntime-node), valgrind, data:<path under
//   ../shared/data>. After a run, scripts/check-skips fails when a case skipped although what it
//   names is present (scripts/test runs it, and CI runs that).
#ifndef TRAJCAST_TESTS_SUPPORT_SKIP_H_
#define TRAJCAST_TESTS_SUPPORT_SKIP_H_

#include <doctest/doctest.h>

#include <sstream>
#include <string>

namespace trajcast::testing {

inline constexpr int kSkipExitCode = 77;  // CTest SKIP_RETURN_CODE, as automake's convention

// Records that the running test case skipped (defined in tests/support/doctest_main.cc).
void RecordSkip(const std::string& requirement);

}  // namespace trajcast::testing

#define TRAJCAST_SKIP(requirement, why)                                    \
  do {                                                                     \
    std::ostringstream trajcast_skip_why_;                                 \
    trajcast_skip_why_ << why;                                             \
    ::trajcast::testing::RecordSkip(requirement);                          \
    MESSAGE("SKIPPED (needs " << (requirement) << "): " << trajcast_skip_why_.str()); \
    return;                                                                \
  } while (0)

#endif  // TRAJCAST_TESTS_SUPPORT_SKIP_H_
