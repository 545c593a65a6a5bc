// The skip exit's positive control (tests/check_skip_exit.cmake runs it case by case): a case
// that calls TRAJCAST_SKIP must make the process exit 77, a case that passes 0, one that fails 1.
#include <doctest/doctest.h>

#include "tests/support/skip.h"

TEST_CASE("skips") {
  TRAJCAST_SKIP("data:no_such_file", "the fixture always skips");
  FAIL("not reached: TRAJCAST_SKIP returns");
}

TEST_CASE("passes") { CHECK(1 + 1 == 2); }

TEST_CASE("fails") { CHECK(1 + 1 == 3); }
