#include <doctest/doctest.h>

#include <string>

#include "tests/support/model_fixtures.h"
#include "trajcast/forecaster.h"
#include "trajcast/trajcast.h"

extern "C" int trajcast_c_api_smoke(const uint8_t* model, size_t model_size, float* first_step_xy);

TEST_SUITE("runtime.c_api") {
  TEST_CASE("the C API works from C99 code and agrees with the C++ API") {
    trajcast::testing::SmallModelOptions o;
    const auto spec = trajcast::testing::SmallModel(o);
    const trajcast::testing::AlignedBytes model(trajcast::formats::BuildModelFile(spec));
    float c_first[2] = {0, 0};
    CHECK(trajcast_c_api_smoke(model.data(), model.size, c_first) == 0);

    std::vector<double> past;
    for (uint32_t t = 0; t < o.alpha; ++t) {
      past.push_back(500.0 + 2.0 * t);
      past.push_back(300.0);
    }
    const auto expect = trajcast::testing::RefForecast(spec, past);
    CHECK(c_first[0] == doctest::Approx(expect[0]).epsilon(1e-5));
    CHECK(c_first[1] == doctest::Approx(expect[1]).epsilon(1e-5));
  }

  TEST_CASE("tc_version is the release the headers name, MAJOR.MINOR.PATCH") {
    const std::string parts = std::to_string(TRAJCAST_VERSION_MAJOR) + "." + std::to_string(TRAJCAST_VERSION_MINOR) +
                              "." + std::to_string(TRAJCAST_VERSION_PATCH);
    CHECK(std::string(TRAJCAST_VERSION_STRING) == parts);
    REQUIRE(tc_version() != nullptr);
    CHECK(std::string(tc_version()) == TRAJCAST_VERSION_STRING);
  }
}
