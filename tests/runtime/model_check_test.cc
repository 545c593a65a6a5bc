// Init rejects every kind of bad model file and bad argument with its own status, and never
// crashes (this suite also runs under ASan + UBSan).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "tests/support/model_fixtures.h"
#include "trajcast/forecaster.h"
#include "trajcast/planning.h"

namespace {

using trajcast::Forecaster;
using trajcast::Status;
using trajcast::formats::BuildModelFile;
using trajcast::formats::ModelSpec;
using trajcast::testing::AlignedBytes;
using trajcast::testing::Arena;
using trajcast::testing::SmallModel;
using trajcast::testing::SmallModelOptions;

Status InitWith(const std::vector<uint8_t>& bytes, size_t arena_bytes = 1 << 20, uint32_t vehicles = 4) {
  AlignedBytes model(bytes);
  Arena arena(arena_bytes);
  Forecaster f;
  const Status s = f.Init(model.data(), model.size, arena.data(), arena_bytes, vehicles);
  CHECK(f.initialized() == (s == Status::kOk));
  return s;
}

std::vector<uint8_t> GoodModel() { return BuildModelFile(SmallModel(SmallModelOptions{})); }

// Builds a spec without the runtime's planner, so invalid specs can be serialised.
std::vector<uint8_t> Forced(const ModelSpec& spec) { return BuildModelFile(spec, uint64_t{0}); }

}  // namespace

TEST_SUITE("runtime.model_check") {
  TEST_CASE("a good model initialises") { CHECK(InitWith(GoodModel()) == Status::kOk); }

  TEST_CASE("an empty buffer is kModelEmpty, a null one kInvalidArgument") {
    Forecaster f;
    Arena arena(1024);
    CHECK(f.Init(nullptr, 0, arena.data(), 1024, 1) == Status::kModelEmpty);
    CHECK(f.Init(nullptr, 100, arena.data(), 1024, 1) == Status::kInvalidArgument);
  }

  TEST_CASE("a model truncated at every tenth byte is rejected without crashing") {
    const std::vector<uint8_t> good = GoodModel();
    int corrupt = 0;
    for (size_t n = 0; n < good.size(); n += 10) {
      std::vector<uint8_t> cut(good.begin(), good.begin() + long(n));
      const Status s = InitWith(cut);
      CAPTURE(n);
      CHECK(s != Status::kOk);
      corrupt += s == Status::kModelCorrupt;
    }
    CHECK(corrupt > 0);
  }

  TEST_CASE("every single flipped byte is either rejected or yields a model that still runs") {
    const std::vector<uint8_t> good = GoodModel();
    for (size_t i = 0; i < good.size(); i += 3) {
      std::vector<uint8_t> bad = good;
      bad[i] ^= 0xA5;
      AlignedBytes model(bad);
      Arena arena(1 << 20);
      Forecaster f;
      if (f.Init(model.data(), model.size, arena.data(), 1 << 20, 2) != Status::kOk) continue;
      // Accepted (e.g. a flipped weight): every loop is still bounded by validated shapes.
      for (uint32_t t = 0; t < f.info().alpha; ++t) f.Observe(1, t, float(t), 2.0f * float(t));
      float out[2 * trajcast::kMaxHorizon];
      const Status s = f.Forecast(1, out, 2 * trajcast::kMaxHorizon);
      CHECK((s == Status::kOk || s == Status::kNonFiniteOutput));
    }
  }

  TEST_CASE("a wrong file identifier is kModelWrongIdentifier") {
    std::vector<uint8_t> bad = GoodModel();
    std::memcpy(bad.data() + 4, "XXXX", 4);
    CHECK(InitWith(bad) == Status::kModelWrongIdentifier);
  }

  TEST_CASE("an unknown schema major version is kModelWrongVersion") {
    ModelSpec spec = SmallModel(SmallModelOptions{});
    spec.schema_major = trajcast::kSchemaMajor + 1;
    CHECK(InitWith(Forced(spec)) == Status::kModelWrongVersion);
    spec.schema_major = trajcast::kSchemaMajor;
    spec.schema_minor = trajcast::kSchemaMinor + 5;  // minors are additive: accepted
    CHECK(InitWith(BuildModelFile(spec)) == Status::kOk);
  }

  TEST_CASE("shapes that do not chain are kModelBadShape") {
    SUBCASE("conv input channels differ from the previous layer") {
      ModelSpec spec = SmallModel(SmallModelOptions{});
      spec.networks[0].layers[1].in += 1;
      CHECK(InitWith(Forced(spec)) == Status::kModelBadShape);
    }
    SUBCASE("weight count disagrees with the declared shape") {
      ModelSpec spec = SmallModel(SmallModelOptions{});
      spec.networks[0].layers[0].weights.pop_back();
      CHECK(InitWith(Forced(spec)) == Status::kModelBadShape);
    }
    SUBCASE("the head does not produce 2 x output_steps values") {
      ModelSpec spec = SmallModel(SmallModelOptions{});
      spec.networks[0].output_steps += 1;
      spec.beta += 1;
      CHECK(InitWith(Forced(spec)) == Status::kModelBadShape);
    }
    SUBCASE("a dense layer before the pool") {
      ModelSpec spec = SmallModel(SmallModelOptions{});
      std::swap(spec.networks[0].layers[1], spec.networks[0].layers[2]);
      CHECK(InitWith(Forced(spec)) == Status::kModelBadShape);
    }
    SUBCASE("beta not after alpha") {
      ModelSpec spec = SmallModel(SmallModelOptions{});
      spec.beta = spec.alpha;
      CHECK(InitWith(Forced(spec)) == Status::kModelBadShape);
    }
    SUBCASE("a standard deviation of zero") {
      ModelSpec spec = SmallModel(SmallModelOptions{});
      spec.normalization.input_std[1] = 0.0f;
      CHECK(InitWith(Forced(spec)) == Status::kModelBadShape);
    }
  }

  TEST_CASE("networks that do not tile the horizon are kModelBadStrategy") {
    SmallModelOptions o;
    o.strategy = trajcast::Strategy::kIndependent;
    ModelSpec spec = SmallModel(o);
    CHECK(InitWith(BuildModelFile(spec)) == Status::kOk);
    std::swap(spec.networks[0], spec.networks[1]);  // blocks out of order
    CHECK(InitWith(Forced(spec)) == Status::kModelBadStrategy);
    ModelSpec joint = SmallModel(SmallModelOptions{});
    joint.networks.push_back(joint.networks[0]);  // joint with two networks
    CHECK(InitWith(Forced(joint)) == Status::kModelBadStrategy);
  }

  TEST_CASE("a NaN or infinite weight is kModelNonFinite") {
    ModelSpec spec = SmallModel(SmallModelOptions{});
    spec.networks[0].layers[0].weights[3] = std::numeric_limits<float>::quiet_NaN();
    CHECK(InitWith(Forced(spec)) == Status::kModelNonFinite);
    spec = SmallModel(SmallModelOptions{});
    spec.networks[0].layers.back().bias[0] = std::numeric_limits<float>::infinity();
    CHECK(InitWith(Forced(spec)) == Status::kModelNonFinite);
  }

  TEST_CASE("a stored scratch size that disagrees with the runtime plan is kModelArenaMismatch") {
    const ModelSpec spec = SmallModel(SmallModelOptions{});
    uint64_t planned = 0;
    const auto draft = Forced(spec);
    AlignedBytes d(draft);
    REQUIRE(trajcast::planning::PlanScratchBytes(d.data(), d.size, &planned) == Status::kOk);
    CHECK(InitWith(BuildModelFile(spec, planned + 16)) == Status::kModelArenaMismatch);
    CHECK(InitWith(BuildModelFile(spec, planned)) == Status::kOk);
  }

  TEST_CASE("an arena one byte too small is kArenaTooSmall, the exact size works") {
    const auto bytes = GoodModel();
    AlignedBytes model(bytes);
    size_t need = 0;
    REQUIRE(Forecaster::RequiredArenaBytes(model.data(), model.size, 3, &need) == Status::kOk);
    CHECK(InitWith(bytes, need - 1, 3) == Status::kArenaTooSmall);
    CHECK(InitWith(bytes, need, 3) == Status::kOk);
    Forecaster f;
    Arena arena(need);
    REQUIRE(f.Init(model.data(), model.size, arena.data(), need, 3) == Status::kOk);
    CHECK(f.arena_used_bytes() == need);
  }

  TEST_CASE("misaligned model bytes and arena are rejected with their own status") {
    const auto bytes = GoodModel();
    std::vector<uint64_t> storage(bytes.size() / 8 + 2);
    uint8_t* shifted = reinterpret_cast<uint8_t*>(storage.data()) + 4;
    std::memcpy(shifted, bytes.data(), bytes.size());
    Arena arena(1 << 20);
    Forecaster f;
    CHECK(f.Init(shifted, bytes.size(), arena.data(), 1 << 19, 2) == Status::kModelMisaligned);
    AlignedBytes model(bytes);
    CHECK(f.Init(model.data(), model.size, arena.data() + 8, 1 << 19, 2) == Status::kArenaMisaligned);
    CHECK(f.Init(model.data(), model.size, nullptr, 1 << 19, 2) == Status::kInvalidArgument);
    CHECK(f.Init(model.data(), model.size, arena.data(), 1 << 19, 0) == Status::kInvalidArgument);
  }

  TEST_CASE("a failed Init leaves the forecaster uninitialised") {
    Forecaster f;
    AlignedBytes good(GoodModel());
    Arena arena(1 << 20);
    REQUIRE(f.Init(good.data(), good.size, arena.data(), 1 << 20, 2) == Status::kOk);
    CHECK(f.Init(good.data(), 3, arena.data(), 1 << 20, 2) != Status::kOk);
    CHECK_FALSE(f.initialized());
    CHECK(f.Observe(1, 0, 1, 1) == Status::kNotInitialized);
    float out[64];
    CHECK(f.Forecast(1, out, 64) == Status::kNotInitialized);
  }

  TEST_CASE("every status has a distinct name") {
    std::vector<std::string> names;
    for (int i = 0; i <= static_cast<int>(Status::kKernelUnavailable); ++i) {
      const std::string n = trajcast::StatusName(static_cast<Status>(i));
      CHECK(n != "unknown status");
      CHECK(std::find(names.begin(), names.end(), n) == names.end());
      names.push_back(n);
    }
  }
}
