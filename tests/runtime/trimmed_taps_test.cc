// Schema 1.7 trimmed folded kernels: each kernel stores only the taps its positions read inside the
// sequence. The contract: a trimmed file forecasts the same bits as the untrimmed file of the same
// fold, for every weight type and layout on every kernel path; it reads fewer bytes; a bad tap
// range is refused at Init; a 1.6 runtime (which ignores the two vectors) refuses the file rather
// than misreading it.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "tests/runtime/folded_fixtures.h"
#include "toolchain/export/fold.h"
#include "trajcast/forecaster.h"

namespace {

using trajcast::Forecaster;
using trajcast::KernelPath;
using trajcast::Status;
using trajcast::exporter::FoldModel;
using trajcast::exporter::FoldOptions;
using trajcast::formats::BuildModelFile;
using trajcast::formats::LayerSpec;
using trajcast::formats::ModelSpec;
using trajcast::formats::WeightLayout;
using trajcast::formats::WeightType;
using trajcast::testing::AlignedBytes;
using trajcast::testing::KernelPaths;
using trajcast::testing::RefForecast;
using trajcast::testing::runtime::Past;
using trajcast::testing::runtime::Paper;
using trajcast::testing::runtime::Rig;

// What the runtime says of the file (written with its scratch field 0, so the writer does not ask
// the runtime first): the first problem found, else kModelArenaMismatch.
Status InitStatus(const ModelSpec& spec) {
  AlignedBytes m(BuildModelFile(spec, 0));
  size_t need = 0;
  return Forecaster::RequiredArenaBytes(m.data(), m.size, 1, &need);
}

LayerSpec& Fold(ModelSpec& spec) { return spec.networks[0].layers[0]; }

}  // namespace

TEST_SUITE("runtime.trimmed") {
  TEST_CASE("trimmed folded kernels forecast the bits of the untrimmed fold, every weight type and layout, every kernel path") {
    const ModelSpec paper = Paper();
    const std::vector<std::vector<double>> pasts = {Past(25, 400, 300, 6.0, -2.0), Past(25, 900, 150, -3.5, 1.0)};
    struct Form {
      WeightType weights;
      WeightLayout layout;
    };
    for (const Form form : {Form{WeightType::kFloat32, WeightLayout::kBlocked16}, Form{WeightType::kFloat32, WeightLayout::kPlain},
                            Form{WeightType::kFloat16, WeightLayout::kBlocked16}, Form{WeightType::kInt8, WeightLayout::kBlocked16},
                            Form{WeightType::kInt8, WeightLayout::kTapPairs4}}) {
      CAPTURE(int(form.weights));
      CAPTURE(int(form.layout));
      FoldOptions o;
      o.weights = form.weights;
      o.layout = form.layout;
      const ModelSpec trimmed = FoldModel(paper, o);
      o.trim_taps = false;
      const ModelSpec whole = FoldModel(paper, o);
      const LayerSpec& t = trimmed.networks[0].layers[0];
      const LayerSpec& w = whole.networks[0].layers[0];
      CHECK(t.weight_layout == w.weight_layout);
      CHECK(w.kernel_first_row.empty());
      // 15 kernels: 7 + 7 edge kernels of 8 .. 14 taps, one interior of 15; 2 input channels.
      REQUIRE(t.kernel_first_row.size() == 16u);
      CHECK(t.kernel_first_row.back() == 338u);
      CHECK(t.kernel_first_tap[t.kernel_of_step[0]] == 7u);   // position 0 reads taps 7 .. 14
      CHECK(t.kernel_first_tap[t.kernel_of_step[24]] == 0u);  // position 24 reads taps 0 .. 7
      CHECK(t.kernel_first_row[t.kernel_of_step[24] + 1] - t.kernel_first_row[t.kernel_of_step[24]] == 16u);
      for (KernelPath path : KernelPaths()) {
        CAPTURE(Forecaster::KernelPathName(path));
        Rig a(trimmed, 1, path), b(whole, 1, path);
        for (const auto& past : pasts) {
          const std::vector<float> ya = a.Run(past), yb = b.Run(past);
          CHECK(std::memcmp(ya.data(), yb.data(), ya.size() * sizeof(float)) == 0);
        }
        // The bytes read: 338 of 450 rows, plus the two small index vectors.
        const uint64_t bytes_per_row = 1024 * (form.weights == WeightType::kFloat32   ? 4
                                               : form.weights == WeightType::kFloat16 ? 2
                                                                                      : 1);
        CHECK(b.f.last_work().weight_bytes - a.f.last_work().weight_bytes == (450 - 338) * bytes_per_row - 31 * 4);
        CHECK(a.f.last_work().multiply_adds == b.f.last_work().multiply_adds);
      }
    }
    // And both against the float64 reference of the unfolded network (fp32).
    const ModelSpec fp32 = FoldModel(paper);
    Rig r(fp32, 1);
    const std::vector<double> ref = RefForecast(paper, pasts[0]);
    const std::vector<float> got = r.Run(pasts[0]);
    double worst = 0;
    for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(double(got[i]) - ref[i]));
    CHECK(worst < 1e-3);
  }

  TEST_CASE("a bad trimmed tap range is kModelBadShape, and a 1.6 runtime's view of a trimmed file is refused") {
    const ModelSpec good = FoldModel(Paper());
    REQUIRE(InitStatus(good) == Status::kModelArenaMismatch);
    const uint32_t k0 = good.networks[0].layers[0].kernel_of_step[0];  // position 0: taps 7 .. 14
    ModelSpec bad = good;
    Fold(bad).kernel_first_tap.clear();  // written as an empty vector: not one entry per kernel
    CHECK(InitStatus(bad) == Status::kModelBadShape);
    bad = good;
    Fold(bad).kernel_first_tap[k0] = 8;  // stores 8 .. 15: position 0 reads tap 7, and 15 is past the window
    CHECK(InitStatus(bad) == Status::kModelBadShape);
    bad = good;
    Fold(bad).kernel_first_tap[k0] = 6;  // stores 6 .. 13: position 0 reads tap 14
    CHECK(InitStatus(bad) == Status::kModelBadShape);
    bad = good;
    Fold(bad).kernel_first_row[0] = 2;
    CHECK(InitStatus(bad) == Status::kModelBadShape);
    bad = good;
    Fold(bad).kernel_first_row[3] += 1;  // not a whole number of taps
    CHECK(InitStatus(bad) == Status::kModelBadShape);
    bad = good;
    Fold(bad).kernel_first_row.pop_back();  // num_kernels entries instead of num_kernels + 1
    CHECK(InitStatus(bad) == Status::kModelBadShape);
    bad = good;
    Fold(bad).kernel_first_row[5] = Fold(bad).kernel_first_row[4] - 2;  // decreasing
    CHECK(InitStatus(bad) == Status::kModelBadShape);
    bad = good;
    Fold(bad).kernel_first_row.back() += 2;  // the last kernel one tap longer than its weights
    CHECK(InitStatus(bad) == Status::kModelBadShape);
    // What a 1.6 runtime reads: it ignores both vectors, so it expects 15 x 15 x 2 x 1024 weights
    // and finds 338 x 1024: its weight count check refuses the file. (Without kernel_first_row the
    // writer packs neither vector.)
    bad = good;
    Fold(bad).kernel_first_row.clear();
    CHECK(InitStatus(bad) == Status::kModelBadShape);
  }
}
