// The folded network form end to end: exporter fold in double precision (toolchain/export/fold.h)
// -> file -> runtime on every compiled kernel path, against the float64 reference of the unfolded
// network. Also: kernel path selection, the constant-velocity residual base, and that files of the
// first schema (layer form only) still load. Batching: batch_test.cc.
// long: the folded form's end-to-end cases, one per weight type and order (fp32, fp16, int8 in
// Blocked16 and the Cortex-M7 order) with each one's refusals
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "tests/runtime/folded_fixtures.h"
#include "toolchain/export/fold.h"
#include "trajcast/forecaster.h"
#include "trajcast/trajcast.h"

namespace {

using trajcast::Forecaster;
using trajcast::KernelPath;
using trajcast::Status;
using trajcast::Strategy;
using trajcast::exporter::CanFold;
using trajcast::exporter::FoldModel;
using trajcast::exporter::FoldOptions;
using trajcast::formats::BuildModelFile;
using trajcast::formats::LayerKind;
using trajcast::formats::ModelSpec;
using trajcast::formats::WeightLayout;
using trajcast::formats::WeightType;
using trajcast::testing::AlignedBytes;
using trajcast::testing::KernelPaths;
using trajcast::testing::RefForecast;
using trajcast::testing::SmallModel;
using trajcast::testing::SmallModelOptions;
using trajcast::testing::runtime::Past;
using trajcast::testing::runtime::Paper;
using trajcast::testing::runtime::Rig;

// The small test model with linear activations (so it folds).
SmallModelOptions LinearSmall() {
  SmallModelOptions so;
  so.activation = trajcast::formats::Activation::kLinear;
  return so;
}

// What Init says of the spec written with its scratch field forced to 0: kModelArenaMismatch
// for a model that is fine otherwise, the first problem found for one that is not.
Status ScratchZeroStatus(const ModelSpec& spec) {
  AlignedBytes m(BuildModelFile(spec, 0));
  size_t need = 0;
  return Forecaster::RequiredArenaBytes(m.data(), m.size, 1, &need);
}

double MaxAbs(const std::vector<float>& got, const std::vector<double>& expect) {
  double worst = 0;
  for (size_t i = 0; i < expect.size(); ++i) worst = std::max(worst, std::abs(double(got[i]) - expect[i]));
  return worst;
}

double MaxRel(const std::vector<float>& got, const std::vector<double>& expect) {
  double worst = 0;
  for (size_t i = 0; i < expect.size(); ++i)
    worst = std::max(worst, std::abs(double(got[i]) - expect[i]) / std::max(1.0, std::abs(expect[i])));
  return worst;
}

}  // namespace

TEST_SUITE("runtime.folded") {
  TEST_CASE("the paper model folds into 15 kernels (14 edge positions, one shared interior) and a single dense") {
    const ModelSpec spec = Paper();
    REQUIRE(CanFold(spec));
    const ModelSpec folded = FoldModel(spec);
    REQUIRE(folded.networks[0].layers.size() == 2u);
    const auto& f = folded.networks[0].layers[0];
    CHECK(f.kind == LayerKind::kFoldedConvPool);
    CHECK(f.window == 15u);
    CHECK(f.window_left == 7u);
    CHECK(f.bias.size() / f.out == 15u);
    CHECK(f.weight_layout == WeightLayout::kBlocked16);  // 1024 channels: the exporter's default holds
    for (uint32_t t = 7; t <= 17; ++t) CHECK(f.kernel_of_step[t] == f.kernel_of_step[7]);
    CHECK(folded.networks[0].layers[1].kind == LayerKind::kDense);
    CHECK(folded.networks[0].layers[1].in == 1024u);
    CHECK(folded.networks[0].layers[1].out == 50u);
    CHECK(folded.schema_minor == trajcast::kSchemaMinor);
  }

  TEST_CASE("the folded paper model is no less accurate than the fp32 layer path, on every kernel path") {
    const ModelSpec spec = Paper();
    const ModelSpec folded = FoldModel(spec);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> pos(100, 1200), vel(-8, 8);
    std::vector<std::vector<double>> pasts;
    for (int i = 0; i < 6; ++i) pasts.push_back(Past(25, pos(rng), pos(rng), vel(rng), vel(rng)));
    std::vector<std::vector<double>> refs;
    for (const auto& p : pasts) refs.push_back(RefForecast(spec, p));

    Rig layers(spec, 1, KernelPath::kScalar);
    double layer_err = 0;
    for (size_t i = 0; i < pasts.size(); ++i) layer_err = std::max(layer_err, MaxAbs(layers.Run(pasts[i]), refs[i]));
    for (KernelPath path : KernelPaths()) {
      CAPTURE(Forecaster::KernelPathName(path));
      Rig rig(folded, 1, path);
      CHECK(rig.f.info().folded);
      CHECK(rig.f.info().weights == trajcast::WeightType::kFloat32);
      CHECK(std::string(rig.f.kernel_path_name()) == Forecaster::KernelPathName(path));
      double err = 0;
      for (size_t i = 0; i < pasts.size(); ++i) err = std::max(err, MaxAbs(rig.Run(pasts[i]), refs[i]));
      Rig simd_layers(spec, 1, path);
      double simd_layer_err = 0;
      for (size_t i = 0; i < pasts.size(); ++i) simd_layer_err = std::max(simd_layer_err, MaxAbs(simd_layers.Run(pasts[i]), refs[i]));
      MESSAGE(std::string(Forecaster::KernelPathName(path)) << ": max abs error vs float64 px: folded " << err << ", layer path "
                                               << simd_layer_err << " (scalar layer path " << layer_err << ")");
      CHECK(err <= layer_err);
      CHECK(simd_layer_err <= std::max(10 * layer_err, 1e-3));
      // Work: 25 positions x valid taps x 2 x 1024 for the fold plus the 1024 x 50 dense.
      CHECK(rig.f.last_work().multiply_adds == (25u * 15 - 2 * 28) * 2 * 1024 + 1024u * 50);
      CHECK(rig.f.last_work().kernel_calls == 2u);
      // Bytes read: every stored kernel row (schema 1.7: each edge kernel without the taps that fall
      // outside the sequence: 7 + 7 kernels of 8 .. 14 taps and the interior one of 15, 2 input
      // channels each), the kernels' biases and tap ranges, then the dense layer.
      const auto& fold = folded.networks[0].layers[0];
      const uint64_t kernels = fold.bias.size() / 1024;
      CHECK(kernels == 15u);
      REQUIRE(fold.kernel_first_row.size() == kernels + 1);
      CHECK(fold.kernel_first_row.back() == (2 * (8 + 9 + 10 + 11 + 12 + 13 + 14) + 15) * 2);
      CHECK(rig.f.last_work().weight_bytes ==
            (fold.kernel_first_row.back() * 1024 + kernels * 1024 + 1024u * 50 + 50) * 4 + (2 * kernels + 1) * 4);
    }
  }

  TEST_CASE("the blocked and the plain weight layouts forecast the same bits, fp32 and fp16, on every kernel path") {
    const ModelSpec spec = Paper();
    const auto past = Past(25, 700, 300, 2.5, 1.0);
    for (WeightType wt : {WeightType::kFloat32, WeightType::kFloat16}) {
      CAPTURE(int(wt));
      FoldOptions blocked_o, plain_o;
      blocked_o.weights = plain_o.weights = wt;
      plain_o.layout = WeightLayout::kPlain;
      const ModelSpec blocked = FoldModel(spec, blocked_o), plain = FoldModel(spec, plain_o);
      REQUIRE(blocked.networks[0].layers[0].weight_layout == WeightLayout::kBlocked16);
      REQUIRE(plain.networks[0].layers[0].weight_layout == WeightLayout::kPlain);
      // The same numbers in another order, and the same float64 reference.
      if (wt == WeightType::kFloat32) CHECK(blocked.networks[0].layers[0].weights != plain.networks[0].layers[0].weights);
      CHECK(RefForecast(blocked, past) == RefForecast(plain, past));
      for (KernelPath path : KernelPaths()) {
        CAPTURE(Forecaster::KernelPathName(path));
        Rig b(blocked, 1, path), p(plain, 1, path);
        const auto out_b = b.Run(past), out_p = p.Run(past);
        CHECK(out_b == out_p);  // each sum runs in the same order in both layouts
        CHECK(MaxRel(out_b, RefForecast(spec, past)) < (wt == WeightType::kFloat32 ? 1e-5 : 1e-3));
      }
    }
    // A width that is not a multiple of 16 is stored plain (the exporter's fallback).
    SmallModelOptions o;
    o.activation = trajcast::formats::Activation::kLinear;  // filters 4, 6
    CHECK(FoldModel(SmallModel(o)).networks[0].layers[0].weight_layout == WeightLayout::kPlain);
  }

  TEST_CASE("fp16 folded weights stay within 1e-3 relative of the float64 reference, on every kernel path") {
    const ModelSpec spec = Paper();
    FoldOptions o;
    o.weights = WeightType::kFloat16;
    const ModelSpec half = FoldModel(spec, o);
    CHECK(half.networks[0].layers[0].weights.empty());
    CHECK(!half.networks[0].layers[0].weights_f16.empty());
    const auto past = Past(25, 640, 360);
    const auto ref = RefForecast(spec, past);
    for (KernelPath path : KernelPaths()) {
      CAPTURE(Forecaster::KernelPathName(path));
      Rig rig(half, 1, path);
      CHECK(rig.f.info().weights == trajcast::WeightType::kFloat16);
      CHECK(std::string(Forecaster::WeightTypeName(rig.f.info().weights)) == "fp16");
      const auto out = rig.Run(past);
      double scale = 0;
      for (double v : ref) scale = std::max(scale, std::abs(v));
      MESSAGE(std::string(Forecaster::KernelPathName(path)) << " fp16: max abs error " << MaxAbs(out, ref)
              << " px, relative to the largest output " << MaxAbs(out, ref) / scale << " (largest " << scale << " px)");
      CHECK(MaxRel(out, ref) < 1e-3);
      // The runtime computes exactly what the file holds: the fp16 file's own float64 reference.
      CHECK(MaxRel(out, RefForecast(half, past)) < 1e-5);
    }
  }

  TEST_CASE("every strategy folds and forecasts like the unfolded float64 reference, on every kernel path") {
    for (Strategy s : {Strategy::kJoint, Strategy::kIndependent, Strategy::kIterative}) {
      for (bool relative : {true, false}) {
        SmallModelOptions o;
        o.strategy = s;
        o.relative = relative;
        o.activation = trajcast::formats::Activation::kLinear;
        o.filters = {20, 36};
        o.dense = {24, 12};
        const ModelSpec spec = SmallModel(o);
        const ModelSpec folded = FoldModel(spec);
        const auto past = Past(o.alpha, 600, 300);
        const auto ref = RefForecast(spec, past);
        for (KernelPath path : KernelPaths()) {
          CAPTURE(Forecaster::KernelPathName(path));
          CAPTURE(int(s));
          Rig rig(folded, 2, path);
          CHECK(MaxRel(rig.Run(past), ref) < 1e-5);
        }
      }
    }
  }

  TEST_CASE("a ReLU conv model does not fold and keeps the layer path") {
    SmallModelOptions o;  // ReLU by default
    const ModelSpec spec = SmallModel(o);
    CHECK_FALSE(CanFold(spec));
    const ModelSpec same = FoldModel(spec);
    CHECK(same.networks[0].layers.size() == spec.networks[0].layers.size());
    Rig rig(same, 1);
    CHECK_FALSE(rig.f.info().folded);
    CHECK(rig.f.info().batch_capacity == 1u);
  }

  TEST_CASE("a ReLU paper model with its convs blocked by 16 forecasts like the plain layers, on every kernel path") {
    ModelSpec plain = Paper();
    auto& layers = plain.networks[0].layers;
    for (size_t i = 0; i + 1 < layers.size(); ++i) layers[i].activation = trajcast::formats::Activation::kRelu;  // linear head
    ModelSpec blocked = plain;
    trajcast::exporter::PackConvLayers(&blocked);
    // 24 channels stay plain, 32..1024 are blocked.
    CHECK(blocked.networks[0].layers[0].weight_layout == WeightLayout::kPlain);
    for (size_t i = 1; i < 7; ++i) CHECK(blocked.networks[0].layers[i].weight_layout == WeightLayout::kBlocked16);
    ModelSpec back = blocked;
    trajcast::exporter::PackConvLayers(&back, WeightLayout::kPlain);
    CHECK(back.networks[0].layers[3].weights == plain.networks[0].layers[3].weights);
    const auto past = Past(25, 500, 420, -3.0, 2.0);
    const auto ref = RefForecast(plain, past);
    CHECK(RefForecast(blocked, past) == ref);
    Rig scalar_plain(plain, 1, KernelPath::kScalar);
    const double plain_err = MaxAbs(scalar_plain.Run(past), ref);
    for (KernelPath path : KernelPaths()) {
      CAPTURE(Forecaster::KernelPathName(path));
      Rig rig(blocked, 1, path);
      CHECK_FALSE(rig.f.info().folded);
      const double err = MaxAbs(rig.Run(past), ref);
      MESSAGE(std::string(Forecaster::KernelPathName(path)) << " ReLU layers, blocked convs: max abs error vs float64 "
              << err << " px (scalar plain layers " << plain_err << ")");
      CHECK(err <= std::max(10 * plain_err, 1e-3));
    }
    // A blocked conv whose width is not a multiple of 16 is refused at Init.
    ModelSpec bad = blocked;
    bad.networks[0].layers[0].weight_layout = WeightLayout::kBlocked16;
    AlignedBytes m(BuildModelFile(bad, 0));
    size_t need = 0;
    CHECK(Forecaster::RequiredArenaBytes(m.data(), m.size, 1, &need) == Status::kModelBadShape);
  }

  TEST_CASE("a linear conv stack with a ReLU dense chain folds the convs and keeps the dense layers") {
    SmallModelOptions o;
    o.activation = trajcast::formats::Activation::kLinear;
    ModelSpec spec = SmallModel(o);
    for (auto& l : spec.networks[0].layers)
      if (l.kind == LayerKind::kDense && &l != &spec.networks[0].layers.back()) l.activation = trajcast::formats::Activation::kRelu;
    const ModelSpec folded = FoldModel(spec);
    CHECK(folded.networks[0].layers.size() == 3u);  // folded, dense relu, head
    const auto past = Past(o.alpha, 50, 70);
    Rig rig(folded, 1);
    CHECK(MaxRel(rig.Run(past), RefForecast(spec, past)) < 1e-5);
  }

  TEST_CASE("Init picks a kernel path this CPU runs, and a path it cannot run is kKernelUnavailable") {
    Rig rig(FoldModel(Paper()), 1);
    CHECK(rig.f.kernel_path() != KernelPath::kAuto);
    CHECK(Forecaster::KernelPathAvailable(rig.f.kernel_path()));
    MESSAGE("kernel path chosen: " << std::string(rig.f.kernel_path_name()));
    for (KernelPath p : {KernelPath::kScalar, KernelPath::kAvx2, KernelPath::kAvx512, KernelPath::kNeon, KernelPath::kCortexM7}) {
      Forecaster f;
      const Status s = f.Init(rig.model.data(), rig.model.size, rig.arena.data(), rig.need, 1, p);
      CHECK(s == (Forecaster::KernelPathAvailable(p) ? Status::kOk : Status::kKernelUnavailable));
    }
    CHECK(Forecaster::KernelPathAvailable(KernelPath::kScalar));
#if defined(__x86_64__)
    CHECK_FALSE(Forecaster::KernelPathAvailable(KernelPath::kNeon));
    CHECK_FALSE(Forecaster::KernelPathAvailable(KernelPath::kCortexM7));
#endif
  }

  TEST_CASE("a file written before schema 1.1 (layer form, minor 0) still loads and forecasts") {
    ModelSpec spec = SmallModel(SmallModelOptions{});
    spec.schema_minor = 0;
    const auto past = Past(8, 10, 20);
    Rig rig(spec, 1);
    CHECK(MaxRel(rig.Run(past), RefForecast(spec, past)) < 1e-5);
    // Same scratch plan as 1.0 had: two activation buffers and the window, once.
    CHECK(rig.f.info().batch_capacity == 1u);
    CHECK(rig.f.info().scratch_arena_bytes == (2 * 48 + 16) * 4);  // 8 x 6 floats twice, 8 x 2 floats
  }

  TEST_CASE("the constant-velocity residual base adds the extrapolation, for every strategy") {
    for (Strategy s : {Strategy::kJoint, Strategy::kIndependent, Strategy::kIterative}) {
      for (uint32_t span : {1u, 3u, 7u}) {
        SmallModelOptions o;
        o.strategy = s;
        ModelSpec spec = SmallModel(o);
        spec.normalization.residual_base = trajcast::formats::ResidualBase::kConstantVelocity;
        spec.normalization.velocity_span = span;
        const auto past = Past(o.alpha, 300, 200, 4.0, 2.0);
        Rig rig(spec, 1);
        CAPTURE(int(s));
        CAPTURE(span);
        CHECK(MaxRel(rig.Run(past), RefForecast(spec, past)) < 1e-5);
        // Zero network output: exactly constant velocity plus the output mean.
        for (auto& net : spec.networks)
          for (auto& l : net.layers) {
            std::fill(l.weights.begin(), l.weights.end(), 0.0f);
            std::fill(l.bias.begin(), l.bias.end(), 0.0f);
          }
        spec.normalization.output_mean = {0.0f, 0.0f};
        Rig zero(spec, 1);
        const auto out = zero.Run(past);
        const double vx = (past[14] - past[14 - 2 * span]) / span, vy = (past[15] - past[15 - 2 * span]) / span;
        // The iterative rollout re-takes v from the rolled window at each step: only its first
        // step is the window's own extrapolation.
        for (uint32_t step = 0; step < (s == Strategy::kIterative ? 1u : 6u); ++step) {
          CHECK(out[2 * step] == doctest::Approx(past[14] + (step + 1) * vx));
          CHECK(out[2 * step + 1] == doctest::Approx(past[15] + (step + 1) * vy));
        }
      }
    }
  }

  TEST_CASE("a velocity span outside 1 to alpha-1 is kModelBadShape") {
    ModelSpec spec = SmallModel(SmallModelOptions{});
    spec.normalization.residual_base = trajcast::formats::ResidualBase::kConstantVelocity;
    for (uint32_t span : {0u, 8u}) {
      spec.normalization.velocity_span = span;
      AlignedBytes m(BuildModelFile(spec, 0));
      size_t need = 0;
      CHECK(Forecaster::RequiredArenaBytes(m.data(), m.size, 1, &need) == Status::kModelBadShape);
    }
  }

  TEST_CASE("int8 folded weights (schema 1.4) stay within 1e-2 relative of the float64 reference, on every kernel path") {
    const ModelSpec spec = Paper();
    FoldOptions o;
    o.weights = WeightType::kInt8;
    const ModelSpec q = FoldModel(spec, o);
    const auto& f = q.networks[0].layers[0];
    CHECK(f.weights.empty());
    CHECK(f.weights_f16.empty());
    REQUIRE(f.weights_i8.size() == size_t(338) * 1024);  // the trimmed rows (schema 1.7) x 1024 channels
    REQUIRE(f.weight_scales.size() == f.bias.size());
    CHECK(*std::min_element(f.weights_i8.begin(), f.weights_i8.end()) >= -127);
    // Every (kernel, channel) uses its full range: the largest |q| of each column is 127.
    size_t full = 0;
    for (size_t k = 0; k < 15; ++k)
      for (size_t c = 0; c < 1024; ++c) {
        int m = 0;
        for (size_t d = 0; d < 15; ++d)
          for (size_t i = 0; i < 2 && trajcast::formats::FoldedStoresTap(f, k, d); ++i)
            m = std::max(m, std::abs(int(f.weights_i8[trajcast::formats::FoldedWeightIndex(f, k, d, i, c)])));
        full += m == 127;
      }
    CHECK(full == size_t(15) * 1024);
    // The exporter balanced the input channels (x and y have stds 100 and 50 here): input_std and
    // the weights changed together, so the float64 forecast of the file is the model's.
    CHECK(q.normalization.input_std != spec.normalization.input_std);
    const auto past = Past(25, 640, 360);
    const auto ref = RefForecast(spec, past);
    double scale = 0;
    for (double v : ref) scale = std::max(scale, std::abs(v));
    for (KernelPath path : KernelPaths()) {
      CAPTURE(Forecaster::KernelPathName(path));
      FoldOptions plain_o = o;
      plain_o.layout = WeightLayout::kPlain;
      Rig rig(q, 1, path), plain(FoldModel(spec, plain_o), 1, path);
      CHECK(rig.f.info().weights == trajcast::WeightType::kInt8);
      const auto out = rig.Run(past);
      CHECK(out == plain.Run(past));  // the layouts give the same bits
      MESSAGE(std::string(Forecaster::KernelPathName(path)) << " int8: max abs error " << MaxAbs(out, ref)
              << " px, relative to the largest output " << MaxAbs(out, ref) / scale << " (largest " << scale << " px)");
      CHECK(MaxRel(out, ref) < 1e-2);
      // The runtime computes exactly what the file holds: the int8 file's own float64 reference.
      CHECK(MaxRel(out, RefForecast(q, past)) < 1e-5);
    }
  }

  TEST_CASE("an int8 folded op without its scales, with a wrong count, negative, non-finite scales or q = -128 is rejected") {
    const SmallModelOptions so = LinearSmall();
    FoldOptions o;
    o.weights = WeightType::kInt8;
    const ModelSpec good = FoldModel(SmallModel(so), o);
    REQUIRE(ScratchZeroStatus(good) == Status::kModelArenaMismatch);  // forced scratch 0; everything else is fine
    CHECK_NOTHROW(BuildModelFile(good));
    ModelSpec bad = good;
    bad.networks[0].layers[0].weight_scales.pop_back();
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers[0].weights_i8.pop_back();
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers[0].weight_scales[3] = -0.5f;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers[0].weight_scales[0] = std::nanf("");
    CHECK(ScratchZeroStatus(bad) == Status::kModelNonFinite);
    bad = good;
    bad.networks[0].layers[0].weights_i8[7] = -128;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    // An fp32 fold relabelled Int8: the writer stores empty int8 kernels and scales, Init refuses them.
    bad = FoldModel(SmallModel(so));
    bad.networks[0].layers[0].weight_type = WeightType::kInt8;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
  }

  TEST_CASE("binary16 dense weights (schema 1.5): reduced-precision folds store them, and a bad count, a non-finite half or a relabelled type is rejected") {
    const SmallModelOptions so = LinearSmall();
    FoldOptions o;
    o.weights = WeightType::kFloat16;
    const ModelSpec good = FoldModel(SmallModel(so), o);
    const auto& dense = good.networks[0].layers.back();
    REQUIRE(dense.kind == LayerKind::kDense);
    CHECK(dense.weight_type == WeightType::kFloat16);
    CHECK(dense.weights.empty());
    CHECK(dense.weights_f16.size() == size_t{dense.in} * dense.out);
    ModelSpec huge = SmallModel(so);  // a dense weight beyond binary16's range is refused, not stored as infinity
    for (float& w : huge.networks[0].layers.back().weights) w *= 1e6f;
    CHECK_THROWS_WITH_AS(FoldModel(huge, o), doctest::Contains("dense weight overflows float16"), std::runtime_error);
    o.reduced_dense = false;  // the kernels in fp16, the dense kept in fp32
    CHECK(FoldModel(SmallModel(so), o).networks[0].layers.back().weight_type == WeightType::kFloat32);
    CHECK(FoldModel(SmallModel(so)).networks[0].layers.back().weight_type == WeightType::kFloat32);  // fp32 fold
    REQUIRE(ScratchZeroStatus(good) == Status::kModelArenaMismatch);  // forced scratch 0; everything else is fine
    ModelSpec bad = good;
    bad.networks[0].layers.back().weights_f16.pop_back();
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers.back().weights_f16[1] = 0x7E00;  // NaN
    CHECK(ScratchZeroStatus(bad) == Status::kModelNonFinite);
    bad = good;
    bad.networks[0].layers.back().weights_f16[2] = 0xFC00;  // -infinity
    CHECK(ScratchZeroStatus(bad) == Status::kModelNonFinite);
    bad = good;  // relabelled fp32: the writer stores the (empty) float vector, Init refuses it
    bad.networks[0].layers.back().weight_type = WeightType::kFloat32;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = FoldModel(SmallModel(so));  // and an fp32 dense relabelled fp16
    bad.networks[0].layers.back().weight_type = WeightType::kFloat16;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;  // relabelled int8 (schema 1.6): the writer stores the (empty) int8 vectors, Init refuses them
    bad.networks[0].layers.back().weight_type = WeightType::kInt8;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    // The file reads back as written, and forecasts on every path as its own float64 reference.
    const ModelSpec back = trajcast::formats::ParseModelFile(BuildModelFile(good));
    CHECK(back.networks[0].layers.back().weights_f16 == dense.weights_f16);
    const auto past = Past(good.alpha, 640, 360);
    for (KernelPath path : KernelPaths()) {
      CAPTURE(Forecaster::KernelPathName(path));
      Rig rig(good, 1, path);
      CHECK(rig.f.info().weights == trajcast::WeightType::kFloat16);
      CHECK(MaxRel(rig.Run(past), RefForecast(good, past)) < 1e-5);
    }
  }

  TEST_CASE("int8 in the Cortex-M7 order (schema 1.6: TapPairs4 kernels, int8 dense) runs on every kernel path as its float64 reference") {
    const ModelSpec spec = Paper();
    FoldOptions o;
    o.weights = WeightType::kInt8;
    o.layout = WeightLayout::kTapPairs4;
    const ModelSpec q = FoldModel(spec, o);
    const auto& f = q.networks[0].layers[0];
    REQUIRE(f.weight_layout == WeightLayout::kTapPairs4);
    const auto& dense = q.networks[0].layers.back();
    REQUIRE(dense.kind == LayerKind::kDense);
    CHECK(dense.weight_type == WeightType::kInt8);
    CHECK(dense.weights.empty());
    REQUIRE(dense.weights_i8.size() == size_t{dense.in} * dense.out);
    REQUIRE(dense.weight_scales.size() == dense.out);
    // The same quantised kernels as the Blocked16 int8 fold, only in another order.
    FoldOptions blocked_o;
    blocked_o.weights = WeightType::kInt8;
    const ModelSpec blocked = FoldModel(spec, blocked_o);
    const auto& fb = blocked.networks[0].layers[0];
    REQUIRE(fb.weight_layout == WeightLayout::kBlocked16);
    REQUIRE(f.weight_scales == fb.weight_scales);
    REQUIRE(f.kernel_first_row == fb.kernel_first_row);
    size_t same = 0;
    for (size_t k = 0; k < 15; ++k)
      for (size_t d = 0; d < 15; ++d)
        for (size_t i = 0; i < 2 && trajcast::formats::FoldedStoresTap(f, k, d); ++i)
          for (size_t c = 0; c < 1024; ++c)
            same += f.weights_i8[trajcast::formats::FoldedWeightIndex(f, k, d, i, c)] ==
                    fb.weights_i8[trajcast::formats::FoldedWeightIndex(fb, k, d, i, c)];
    CHECK(same == f.weights_i8.size());
    // The file reads back as written.
    const ModelSpec back = trajcast::formats::ParseModelFile(BuildModelFile(q));
    CHECK(back.networks[0].layers[0].weight_layout == WeightLayout::kTapPairs4);
    CHECK(back.networks[0].layers[0].weights_i8 == f.weights_i8);
    CHECK(back.networks[0].layers.back().weights_i8 == dense.weights_i8);
    CHECK(back.networks[0].layers.back().weight_scales == dense.weight_scales);
    const auto past = Past(25, 640, 360);
    const auto ref = RefForecast(spec, past), own = RefForecast(q, past);
    for (KernelPath path : KernelPaths()) {
      CAPTURE(Forecaster::KernelPathName(path));
      Rig rig(q, 1, path);
      CHECK(rig.f.info().weights == trajcast::WeightType::kInt8);
      const auto out = rig.Run(past);
      MESSAGE(std::string(Forecaster::KernelPathName(path)) << " int8 Cortex-M7 order: max abs error " << MaxAbs(out, ref)
              << " px against the unfolded network, " << MaxAbs(out, own) << " px against the file's own reference");
      CHECK(MaxRel(out, ref) < 3e-2);  // int8 kernels and int8 dense
      CHECK(MaxRel(out, own) < 1e-5);  // the runtime computes exactly what the file holds
    }
  }

  TEST_CASE("int8 dense weights and the TapPairs4 order (schema 1.6): a bad count, scale, q = -128, a float type or a ragged width is rejected") {
    SmallModelOptions so = LinearSmall();
    so.filters = {4, 8};  // 8 channels: TapPairs4 applies
    FoldOptions o;
    o.weights = WeightType::kInt8;
    o.layout = WeightLayout::kTapPairs4;
    const ModelSpec good = FoldModel(SmallModel(so), o);
    REQUIRE(good.networks[0].layers[0].weight_layout == WeightLayout::kTapPairs4);
    REQUIRE(good.networks[0].layers.back().weight_type == WeightType::kInt8);
    REQUIRE(ScratchZeroStatus(good) == Status::kModelArenaMismatch);  // forced scratch 0; everything else is fine
    ModelSpec bad = good;
    bad.networks[0].layers.back().weights_i8.pop_back();
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers.back().weight_scales.pop_back();
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers.back().weight_scales[0] = -1.0f;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers.back().weight_scales[1] = std::nanf("");
    CHECK(ScratchZeroStatus(bad) == Status::kModelNonFinite);
    bad = good;
    bad.networks[0].layers.back().weights_i8[3] = -128;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;  // an fp32 dense relabelled int8: no int8 vectors
    bad.networks[0].layers.back() = FoldModel(SmallModel(so)).networks[0].layers.back();
    bad.networks[0].layers.back().weight_type = WeightType::kInt8;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    // TapPairs4 holds int8 folded kernels only, in whole 4-channel blocks of an even input width.
    FoldOptions f16;
    f16.weights = WeightType::kFloat16;
    bad = FoldModel(SmallModel(so), f16);
    bad.networks[0].layers[0].weight_layout = WeightLayout::kTapPairs4;
    CHECK(ScratchZeroStatus(bad) == Status::kModelUnsupported);
    so.filters = {4, 6};  // 6 channels: the exporter falls back to the plain order, and a file that claims it is refused
    const ModelSpec ragged = FoldModel(SmallModel(so), o);
    CHECK(ragged.networks[0].layers[0].weight_layout == WeightLayout::kPlain);
    bad = ragged;
    bad.networks[0].layers[0].weight_layout = WeightLayout::kTapPairs4;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    // Both forecast on every path as their own float64 reference (the scalar kernels where a set
    // has no variant for the key).
    const auto past = Past(good.alpha, 640, 360);
    for (KernelPath path : KernelPaths()) {
      CAPTURE(Forecaster::KernelPathName(path));
      for (const ModelSpec* m : {&good, &ragged}) {
        Rig rig(*m, 1, path);
        CHECK(MaxRel(rig.Run(past), RefForecast(*m, past)) < 1e-5);
      }
    }
  }

  TEST_CASE("a folded op with bad indices, sizes, steps or non-finite weights is rejected at Init") {
    SmallModelOptions o;
    o.activation = trajcast::formats::Activation::kLinear;
    const ModelSpec good = FoldModel(SmallModel(o));
    CHECK(ScratchZeroStatus(good) == Status::kModelArenaMismatch);  // forced scratch 0; everything else is fine
    ModelSpec bad = good;
    bad.networks[0].layers[0].kernel_of_step[3] = 99;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers[0].steps = 7;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers[0].weights.pop_back();
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers[0].window_left = bad.networks[0].layers[0].window;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad = good;
    bad.networks[0].layers[0].weights[5] = std::nanf("");
    CHECK(ScratchZeroStatus(bad) == Status::kModelNonFinite);
    bad = good;
    bad.networks[0].layers[0].bias[1] = INFINITY;
    CHECK(ScratchZeroStatus(bad) == Status::kModelNonFinite);
    FoldOptions h;
    h.weights = WeightType::kFloat16;
    bad = FoldModel(SmallModel(o), h);
    bad.networks[0].layers[0].weights_f16[2] = 0x7c00;  // +inf
    CHECK(ScratchZeroStatus(bad) == Status::kModelNonFinite);
    bad = good;  // 6 channels cannot be blocked by 16
    REQUIRE(bad.networks[0].layers[0].weight_layout == WeightLayout::kPlain);
    bad.networks[0].layers[0].weight_layout = WeightLayout::kBlocked16;
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
    bad.networks[0].layers[0].weight_layout = static_cast<WeightLayout>(7);  // a layout this runtime does not know
    CHECK(ScratchZeroStatus(bad) == Status::kModelUnsupported);
    bad = good;  // a folded op after the pool position
    bad.networks[0].layers.push_back(bad.networks[0].layers[0]);
    CHECK(ScratchZeroStatus(bad) == Status::kModelBadShape);
  }

  TEST_CASE("float to binary16 rounds to nearest even and saturates to infinity") {
    using trajcast::exporter::FloatToHalf;
    CHECK(FloatToHalf(1.0f) == 0x3c00);
    CHECK(FloatToHalf(-2.0f) == 0xc000);
    CHECK(FloatToHalf(65504.0f) == 0x7bff);
    CHECK(FloatToHalf(70000.0f) == 0x7c00);
    CHECK(FloatToHalf(std::ldexp(1.0f, -24)) == 0x0001);
    CHECK(FloatToHalf(1.0f + std::ldexp(1.0f, -11)) == 0x3c00);  // tie: to even
    CHECK(FloatToHalf(1.0f + 3 * std::ldexp(1.0f, -11)) == 0x3c02);  // tie: to even (up)
    CHECK(FloatToHalf(0.0f) == 0x0000);
  }
}
