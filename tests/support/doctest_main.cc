// The doctest main of every suite: doctest's own, plus the skip exit of tests/support/skip.h.
// Exit kSkipExitCode when at least one case ran, every case that ran called TRAJCAST_SKIP and
// nothing failed; otherwise doctest's exit code (a run of several cases with some skipped exits
// 0 and names the skipped ones on stderr).
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdio>
#include <mutex>
#include <set>
#include <string>

#include "tests/support/skip.h"

namespace {

std::mutex g_mutex;
std::string g_current;            // the test case running now
std::set<std::string> g_started;  // every test case that ran
std::set<std::string> g_skipped;  // those that called TRAJCAST_SKIP

// A listener (not a reporter: it prints nothing) that knows which test case is running.
class SkipListener : public doctest::IReporter {
 public:
  explicit SkipListener(const doctest::ContextOptions&) {}
  void report_query(const doctest::QueryData&) override {}
  void test_run_start() override {}
  void test_run_end(const doctest::TestRunStats&) override {}
  void test_case_start(const doctest::TestCaseData& tc) override {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_current = tc.m_name;
    g_started.insert(g_current);
  }
  void test_case_reenter(const doctest::TestCaseData&) override {}
  void test_case_end(const doctest::CurrentTestCaseStats&) override {}
  void test_case_exception(const doctest::TestCaseException&) override {}
  void subcase_start(const doctest::SubcaseSignature&) override {}
  void subcase_end() override {}
  void log_assert(const doctest::AssertData&) override {}
  void log_message(const doctest::MessageData&) override {}
  void test_case_skipped(const doctest::TestCaseData&) override {}
};

}  // namespace

REGISTER_LISTENER("trajcast_skip", 1, SkipListener);

namespace trajcast::testing {

void RecordSkip(const std::string&) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_skipped.insert(g_current);
}

}  // namespace trajcast::testing

int main(int argc, char** argv) {
  doctest::Context context(argc, argv);
  const int result = context.run();
  if (context.shouldExit()) return result;
  std::lock_guard<std::mutex> lock(g_mutex);
  if (result == 0 && !g_started.empty() && g_skipped.size() == g_started.size()) {
    return trajcast::testing::kSkipExitCode;
  }
  for (const std::string& name : g_skipped) std::fprintf(stderr, "skipped: %s\n", name.c_str());
  return result;
}
