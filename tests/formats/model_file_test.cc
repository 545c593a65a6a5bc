#include <doctest/doctest.h>

#include <stdexcept>

#include "formats/model_file.h"
#include "tests/support/model_fixtures.h"

using trajcast::formats::BuildModelFile;
using trajcast::formats::ParseModelFile;

TEST_SUITE("formats.model_file") {
  TEST_CASE("a built model reads back with the same fields and weights") {
    trajcast::testing::SmallModelOptions o;
    o.strategy = trajcast::Strategy::kIndependent;
    auto spec = trajcast::testing::SmallModel(o);
    spec.provenance.metrics = {{"ade", 3.5}, {"mse", 12.0}};
    spec.provenance.training_data_sha256 = "abc";
    const auto bytes = BuildModelFile(spec);
    const auto back = ParseModelFile(bytes);
    CHECK(back.alpha == spec.alpha);
    CHECK(back.beta == spec.beta);
    CHECK(back.strategy == trajcast::Strategy::kIndependent);
    REQUIRE(back.networks.size() == spec.networks.size());
    CHECK(back.networks[1].first_step == spec.networks[1].first_step);
    CHECK(back.networks[0].layers[0].weights == spec.networks[0].layers[0].weights);
    CHECK(back.normalization.output_std[1] == spec.normalization.output_std[1]);
    CHECK(back.provenance.metrics.size() == 2);
    CHECK(back.provenance.training_data_sha256 == "abc");
    CHECK(back.scratch_arena_bytes > 0);
  }

  TEST_CASE("a Conv1D weight layout (schema 1.2) reads back, files without it read as plain") {
    trajcast::testing::SmallModelOptions o;
    o.filters = {16, 32};
    auto spec = trajcast::testing::SmallModel(o);
    CHECK(ParseModelFile(BuildModelFile(spec)).networks[0].layers[0].weight_layout ==
          trajcast::formats::WeightLayout::kPlain);
    auto& conv = spec.networks[0].layers[1];
    REQUIRE(conv.kind == trajcast::formats::LayerKind::kConv1D);
    conv.weight_layout = trajcast::formats::WeightLayout::kBlocked16;  // any order of the same count is valid
    const auto back = ParseModelFile(BuildModelFile(spec));
    CHECK(back.networks[0].layers[1].weight_layout == trajcast::formats::WeightLayout::kBlocked16);
    CHECK(back.networks[0].layers[1].weights == conv.weights);
    CHECK(back.networks[0].layers[0].weight_layout == trajcast::formats::WeightLayout::kPlain);
  }

  TEST_CASE("the builder refuses a spec the runtime would reject, naming the status") {
    auto spec = trajcast::testing::SmallModel({});
    spec.networks[0].layers[0].weights.pop_back();
    CHECK_THROWS_WITH(BuildModelFile(spec), "the runtime rejects this model: model bad shape");
  }

  TEST_CASE("the reader rejects bytes that are not a model file") {
    CHECK_THROWS_WITH(ParseModelFile({}), "empty model file");
    CHECK_THROWS_WITH(ParseModelFile(std::vector<uint8_t>(32, 0)),
                      "not a trajcast model file (identifier is not \"TCM1\")");
    auto bytes = BuildModelFile(trajcast::testing::SmallModel({}));
    bytes.resize(bytes.size() / 2);
    CHECK_THROWS_WITH(ParseModelFile(bytes), "corrupt model file (FlatBuffers verifier failed)");
  }
}
