// End to end on small synthetic tracks with a tiny CNN: report keys, checkpoints, resume, eval,
// export round trip through the runtime, inspect.
#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "tests/support/train_fixtures.h"
#include "toolchain/train/cnn_model.h"
#include "toolchain/train/methods.h"
#include "toolchain/export/export.h"
#include "toolchain/train/run.h"

namespace tt = trajcast::train;
namespace ex = trajcast::exporter;
namespace tf = trajcast::formats;
namespace fs = std::filesystem;

namespace {

fs::path TempDir(const std::string& name) { return trajcast::testing::FreshTempDir("train", name); }

// 6 sequences of 4 curved tracks of 150 frames (tests/support/train_fixtures.h).
std::string WriteSyntheticTracks(const fs::path& dir) {
  return trajcast::testing::WriteCurvedTracks(dir);
}

tt::TrainSettings TinySettings(const std::string& tracks, const std::string& out) {
  tt::TrainSettings s;
  s.tracks = tracks;
  s.out = out;
  s.stride = 25;
  s.strategies = {tt::CnnStrategy::kJoint, tt::CnnStrategy::kIndependent, tt::CnnStrategy::kIterative};
  s.cnn.residual.constant_velocity = false;  // the layer-form tests below; the folds test exports a residual model
  s.cnn.loss = tt::CnnLoss::kPerAxis;
  s.cnn.weight_decay = 0;
  s.cnn.cnn.activation = trajcast::nn::Activation::kLinear;
  s.cnn.flip = false;
  s.paper_row = false;
  s.bootstrap = 200;
  s.cnn.cnn.filters = {4, 6};
  s.cnn.cnn.dense = {8};
  s.cnn.cnn.pool = trajcast::nn::Pool::kMax;  // the tests below export the folded pooled form
  s.ensemble = 1;                              // one network per strategy; the ensemble tests set more
  s.cnn.epochs = 2;
  s.cnn.batch = 8;
  s.cnn.lr = 1e-3f;
  s.cnn.threads = 1;
  s.progress = false;
  return s;
}

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// Every export form of the run's cnn_<s>.ckpt (folded fp32, layers, fp16, int8) round-trips
// through the runtime and inspects as it should.
void CheckExports(const fs::path& dir, const std::string& out, const nlohmann::json& report, const char* s) {
  CAPTURE(s);
  const std::string model = (dir / (std::string(s) + ".tcm")).string();
  const ex::ExportResult r = ex::ExportCheckpoint((fs::path(out) / ("cnn_" + std::string(s) + ".ckpt")).string(), model);
  CHECK(r.round_trip.windows == report.at("counts").at("test").get<size_t>());
  CHECK(r.round_trip.max_abs_error < 1e-3);
  MESSAGE(std::string(s) << ": round-trip max abs error " << r.round_trip.max_abs_error << " px");
  std::ostringstream text;
  CHECK(ex::InspectModel(tf::ReadFileBytes(model), text));
  CHECK(text.str().find(std::string("strategy ") + s) != std::string::npos);
  CHECK(text.str().find("test_mse") != std::string::npos);
  // A linear model is written folded by default; --no-fold keeps the layers; fp16 folds too.
  CHECK(text.str().find("form: folded") != std::string::npos);
  CHECK(text.str().find("kernel path ") != std::string::npos);
  const std::string ckpt = (fs::path(out) / ("cnn_" + std::string(s) + ".ckpt")).string();
  ex::ExportForm layers;
  layers.fold = false;
  const ex::ExportResult rl = ex::ExportCheckpoint(ckpt, model + ".layers", 1e-3, layers);
  CHECK(rl.round_trip.max_abs_error < 1e-3);
  std::ostringstream text_layers;
  CHECK(ex::InspectModel(tf::ReadFileBytes(model + ".layers"), text_layers));
  CHECK(text_layers.str().find("form: layers") != std::string::npos);
  ex::ExportForm half;
  half.weights = trajcast::formats::WeightType::kFloat16;
  const ex::ExportResult rh = ex::ExportCheckpoint(ckpt, model + ".fp16", 0.1, half);
  ex::ExportForm int8;
  int8.weights = trajcast::formats::WeightType::kInt8;
  const ex::ExportResult r8 = ex::ExportCheckpoint(ckpt, model + ".int8", 2.0, int8);
  std::ostringstream text_int8;
  CHECK(ex::InspectModel(tf::ReadFileBytes(model + ".int8"), text_int8));
  CHECK(text_int8.str().find("int8 weights") != std::string::npos);
  CHECK(text_int8.str().find("schema 1.7") != std::string::npos);
  CHECK(text_int8.str().find(", fp16 weights, linear") != std::string::npos);  // its dense head
  MESSAGE(std::string(s) << ": layer form " << rl.round_trip.max_abs_error << " px, fp16 fold "
                         << rh.round_trip.max_abs_error << " px, int8 fold " << r8.round_trip.max_abs_error << " px");
  CHECK(rh.round_trip.max_abs_error < 0.1);
  CHECK(r8.round_trip.max_abs_error < 2.0);
  CHECK(r8.bytes.size() < rh.bytes.size());
  // trajcast export without --weights: fp16 where its round trip holds (this linear model), fp32
  // and the reason where it does not (a limit fp16 cannot meet; the layer form).
  ex::ExportForm preferred;
  preferred.fp16_when_within = true;
  const ex::ExportResult ra = ex::ExportCheckpoint(ckpt, model + ".auto", 1e-3, preferred);
  CHECK(ra.folded);
  CHECK(ra.weights == trajcast::formats::WeightType::kFloat16);
  CHECK(ra.round_trip.max_abs_error <= preferred.fp16_tolerance);
  CHECK(ra.round_trip.max_abs_error == rh.round_trip.max_abs_error);  // the same fp16 file's numbers
  CHECK(ra.bytes.size() < r.bytes.size());
  std::ostringstream text_auto;
  CHECK(ex::InspectModel(tf::ReadFileBytes(model + ".auto"), text_auto));
  CHECK(text_auto.str().find("fp16 weights") != std::string::npos);
  auto has_note = [](const ex::ExportResult& e, const std::string& what) {
    return std::any_of(e.notes.begin(), e.notes.end(), [&](const std::string& n) { return n.find(what) != std::string::npos; });
  };
  CHECK(has_note(ra, "weights fp16"));
  ex::ExportForm strict = preferred;
  strict.fp16_tolerance = 1e-12;  // below any fp16 rounding
  const ex::ExportResult rs = ex::ExportCheckpoint(ckpt, model + ".strict", 1e-3, strict);
  CHECK(rs.weights == trajcast::formats::WeightType::kFloat32);
  CHECK(rs.round_trip.max_abs_error < 1e-3);
  CHECK(has_note(rs, "the fp16 round trip was"));
  ex::ExportForm kept = preferred;
  kept.fold = false;
  kept.layer_batch = 4;  // the layers kept: ForecastAll runs 4 vehicles per network call
  const ex::ExportResult rk = ex::ExportCheckpoint(ckpt, model + ".kept", 1e-3, kept);
  CHECK(!rk.folded);
  CHECK(rk.weights == trajcast::formats::WeightType::kFloat32);
  CHECK(has_note(rk, "the layer form"));
  CHECK(has_note(rk, "layer form batched: up to 4"));
  CHECK(trajcast::formats::ParseModelFile(rk.bytes).layer_batch == 4u);
  CHECK(trajcast::formats::ParseModelFile(ra.bytes).layer_batch == 0u);  // folded: no Conv1D, always 16
}

}  // namespace

TEST_SUITE("train.run") {
  TEST_CASE("a training run writes every method's metrics, checkpoints, baselines and plots") {
    const fs::path dir = TempDir("run");
    const std::string tracks = WriteSyntheticTracks(dir);
    const std::string out = (dir / "run").string();
    std::ostringstream log;
    const nlohmann::json report = tt::RunTrain(TinySettings(tracks, out), log);
    for (const auto& method : tt::Methods()) {
      const std::string name = method.name;
      CAPTURE(name);
      if (method.paper_config) continue;  // paper_row off
      REQUIRE(report.at("methods").contains(name));
      const auto& m = report.at("methods").at(name);
      for (const char* key : {"mse", "ade", "fde", "median_displacement", "p90_displacement"}) {
        CAPTURE(key);
        CHECK(std::isfinite(m.at(key).get<double>()));
      }
      CHECK(m.at("per_step_rmse").size() == 25);
      CHECK(m.at("block_mse").size() == 5);
    }
    const auto& ind = report.at("methods").at("cnn_independent");
    double sum = 0;
    for (const auto& b : ind.at("block_mse")) sum += b.get<double>();
    CHECK(ind.at("block_mse_sum").get<double>() == doctest::Approx(sum));
    for (const char* key : {"split", "counts", "seed", "settings", "best_method", "tracks"}) CHECK(report.contains(key));
    // Test windows at stride beta (3 per track), train and validation at --stride 25 (5 per track).
    CHECK(report.at("counts").at("windows") == 24 * 3);
    const int tv = report.at("counts").at("train").get<int>() + report.at("counts").at("val").get<int>();
    CHECK(tv % 20 == 0);
    CHECK(tv / 20 * 12 + report.at("counts").at("test").get<int>() == 72);
    CHECK(report.at("intervals").at("methods").at("cnn_joint").at("minus_kalman").at("ade").contains("lo"));
    // Constant acceleration and Kalman beat the mean on smooth tracks.
    CHECK(report.at("methods").at("constant_acceleration").at("mse") < report.at("methods").at("mean").at("mse"));
    // The file on disk is the returned report.
    CHECK(ReadJson(fs::path(out) / "report.json") == report);
    for (const char* f : {"run.json", "baselines.json", "cnn_joint.ckpt", "cnn_independent.ckpt", "cnn_iterative.ckpt",
                          "learning_joint.png", "fig4b_joint_blocks.png", "fig5_independent.png",
                          "learning_iterative.png", "learning_curves.png", "fig3_trajectory.png",
                          "error_vs_horizon.png"}) {
      CAPTURE(f);
      CHECK(fs::exists(fs::path(out) / f));
    }
    CHECK(log.str().find("Table 2") != std::string::npos);
    // A second run into the same directory is refused without --resume / --overwrite.
    CHECK_THROWS_WITH_AS(tt::RunTrain(TinySettings(tracks, out), log), doctest::Contains("--resume"), std::runtime_error);

    // eval on the same tracks: every saved method, same format.
    const nlohmann::json ev = tt::RunEval(tracks, out, (dir / "eval").string(), log, false);
    CHECK(ev.at("methods").size() == 13);
    CHECK(ev.at("counts").at("test") == 72);
    CHECK(ev.at("intervals").at("windows") == 72);
    CHECK(fs::exists(dir / "eval" / "report.json"));

    // Export: runtime forecasts equal the Eigen forward pass, for every strategy.
    for (const char* strategy : {"joint", "independent", "iterative"}) CheckExports(dir, out, report, strategy);
    fs::remove_all(dir);
  }

  TEST_CASE("the test windows and sequences do not change with the training stride") {
    const fs::path dir = TempDir("stride");
    const std::string tracks = WriteSyntheticTracks(dir);
    std::ostringstream log;
    tt::TrainSettings a = TinySettings(tracks, (dir / "a").string());
    a.strategies = {tt::CnnStrategy::kJoint};
    a.cnn.epochs = 1;
    a.plots = false;
    tt::TrainSettings b = a;
    b.out = (dir / "b").string();
    b.stride = 50;
    const nlohmann::json ra = tt::RunTrain(a, log), rb = tt::RunTrain(b, log);
    CHECK(ra.at("split").at("test_sequences") == rb.at("split").at("test_sequences"));
    CHECK(ra.at("split").at("val_sequences") == rb.at("split").at("val_sequences"));
    CHECK(ra.at("counts").at("test") == rb.at("counts").at("test"));
    CHECK(ra.at("counts").at("train").get<int>() * 3 == rb.at("counts").at("train").get<int>() * 5);
    CHECK(ra.at("methods").at("kalman").at("mse") != rb.at("methods").at("kalman").at("mse"));  // refitted on more windows
    // --split random with overlapping windows would leak across the parts: refused.
    tt::TrainSettings r = a;
    r.split.mode = tt::SplitMode::kRandom;
    CHECK_THROWS_WITH_AS(tt::ValidateSettings(r), doctest::Contains("overlapping"), std::runtime_error);
    r.stride = 50;
    CHECK_NOTHROW(tt::ValidateSettings(r));
    fs::remove_all(dir);
  }

  TEST_CASE("cross-validation scores every window once out of fold and writes the interval table") {
    const fs::path dir = TempDir("folds");
    const std::string tracks = WriteSyntheticTracks(dir);
    std::ostringstream log;
    tt::TrainSettings s = TinySettings(tracks, (dir / "cv").string());
    s.strategies = {tt::CnnStrategy::kJoint};
    s.cnn.residual.constant_velocity = true;
    s.cnn.loss = tt::CnnLoss::kIsotropic;
    s.cnn.epochs = 2;
    s.folds = 3;
    s.plots = false;
    const nlohmann::json report = tt::RunTrain(s, log);
    CHECK(report.at("folds").size() == 3);
    CHECK(report.at("crossval").at("windows") == 72);
    CHECK(report.at("crossval").at("sequences") == 6);
    std::set<std::string> tested;
    for (const auto& f : report.at("folds")) {
      for (const auto& q : f.at("test_sequences")) CHECK(tested.insert(q.get<std::string>()).second);
    }
    CHECK(tested.size() == 6);
    const auto& cnn = report.at("crossval").at("methods").at("cnn_joint");
    CHECK(cnn.at("ade").at("lo") <= cnn.at("ade").at("mean"));
    CHECK(cnn.at("ade").at("hi") >= cnn.at("ade").at("mean"));
    CHECK(report.at("crossval").at("methods").at("kalman").contains("minus_kalman") == false);
    CHECK(log.str().find("Cross-validation") != std::string::npos);
    CHECK(fs::exists(dir / "cv" / "fold1" / "cnn_joint.ckpt"));
    // A residual model exports with its base in the file, and the runtime (which adds the
    // constant-velocity base itself) matches the Eigen forward pass in the round trip.
    const auto exported = ex::ExportCheckpoint((dir / "cv" / "fold1" / "cnn_joint.ckpt").string(),
                                                               (dir / "m.tcm").string());
    CHECK(exported.round_trip.windows > 0);
    CHECK(exported.round_trip.max_abs_error <= 1e-3);
    const auto spec = trajcast::formats::ParseModelFile(exported.bytes);
    CHECK(spec.normalization.residual_base == trajcast::formats::ResidualBase::kConstantVelocity);
    // eval on a --folds run: every fold's models forecast every window; a window's error is the
    // mean over the folds' models, so with the same windows for every fold the method's ADE is the
    // mean of the folds' own ADEs.
    const nlohmann::json ev = tt::RunEval(tracks, (dir / "cv").string(), (dir / "ev").string(), log, false);
    CHECK(ev.at("split").at("mode") == "eval_folds");
    REQUIRE(ev.at("folds").size() == 3);
    CHECK(ev.at("intervals").at("windows") == 72);
    CHECK(ev.at("intervals").at("models_per_window") == 3);
    for (const char* m : {"cnn_joint", "kalman", "ridge_cv_residual"}) {
      double mean_ade = 0;
      for (const auto& f : ev.at("folds")) mean_ade += f.at("methods").at(m).at("ade").get<double>() / 3;
      CHECK(ev.at("methods").at(m).at("ade").get<double>() == doctest::Approx(mean_ade).epsilon(1e-6));
      CHECK(ev.at("intervals").at("methods").at(m).at("ade").at("mean").get<double>() ==
            doctest::Approx(mean_ade).epsilon(1e-6));
    }
    CHECK(fs::exists(dir / "ev" / "report.json"));
    fs::remove_all(dir);
  }

  TEST_CASE("an ensemble of seeds averages its members, the checkpoint export reads is the best-validation member") {
    const fs::path dir = TempDir("ensemble");
    const std::string tracks = WriteSyntheticTracks(dir);
    std::ostringstream log;
    tt::TrainSettings s = TinySettings(tracks, (dir / "e").string());
    s.strategies = {tt::CnnStrategy::kJoint};
    s.ensemble = 3;
    s.plots = false;
    const nlohmann::json report = tt::RunTrain(s, log);
    const auto& training = report.at("methods").at("cnn_joint").at("training");
    REQUIRE(training.at("members").size() == 3);
    CHECK(training.at("members")[0].at("seed") == s.split.seed);
    CHECK(training.at("members")[2].at("seed") == s.split.seed + 2);
    const int best = training.at("best_member");
    double best_val = 1e300;  // the default --select ade: the lowest validation ADE
    for (const auto& m : training.at("members")) best_val = std::min(best_val, m.at("val_ade").get<double>());
    CHECK(training.at("members")[static_cast<size_t>(best - 1)].at("val_ade").get<double>() == best_val);
    const auto member = tf::ReadFileBytes((dir / "e" / ("cnn_joint.member" + std::to_string(best) + ".ckpt")).string());
    CHECK(tf::ReadFileBytes((dir / "e" / "cnn_joint.ckpt").string()) == member);
    // The squared error is convex: the mean forecast's MSE is at most the members' mean MSE.
    double member_mse = 0;
    for (const auto& m : training.at("members")) member_mse += m.at("test_mse").get<double>() / 3;
    CHECK(report.at("methods").at("cnn_joint").at("mse").get<double>() <= member_mse + 1e-9);
    CHECK(report.at("methods").at("cnn_joint_best_member").at("mse").get<double>() ==
          doctest::Approx(training.at("members")[static_cast<size_t>(best - 1)].at("test_mse").get<double>()));
    // eval rebuilds the same two methods from the run directory.
    const nlohmann::json ev = tt::RunEval(tracks, (dir / "e").string(), (dir / "ev").string(), log, false);
    CHECK(ev.at("methods").contains("cnn_joint"));
    CHECK(ev.at("methods").contains("cnn_joint_best_member"));
    fs::remove_all(dir);
  }

  TEST_CASE("an ensemble resumes member by member and ends where an uninterrupted run does") {
    const fs::path dir = TempDir("ensemble_resume");
    const std::string tracks = WriteSyntheticTracks(dir);
    std::ostringstream log;
    tt::TrainSettings s = TinySettings(tracks, (dir / "a").string());
    s.strategies = {tt::CnnStrategy::kJoint};
    s.ensemble = 2;
    s.plots = false;
    s.cnn.patience = 100;
    tt::RunTrain(s, log);
    // As if killed while member 2 trained: its checkpoint gone, member 1 done.
    fs::remove(dir / "a" / "cnn_joint.member2.ckpt");
    s.cnn.epochs = 3;
    s.resume = true;
    const nlohmann::json resumed = tt::RunTrain(s, log);
    tt::TrainSettings fresh = s;
    fresh.resume = false;
    fresh.out = (dir / "b").string();
    const nlohmann::json straight = tt::RunTrain(fresh, log);
    // Member 1 trained 2 epochs, then 1 more on resume; member 2 all 3 from scratch: both as the
    // uninterrupted run's.
    for (const char* k : {"cnn_joint.member1.ckpt", "cnn_joint.member2.ckpt"}) {
      const auto h1 = tt::LoadCheckpoint((dir / "a" / k).string()).header.at("nets")[0].at("history");
      const auto h2 = tt::LoadCheckpoint((dir / "b" / k).string()).header.at("nets")[0].at("history");
      REQUIRE(h1.size() == 3);
      REQUIRE(h2.size() == 3);
      for (size_t e = 0; e < 3; ++e) {
        CHECK(h1[e].at("val_ade").get<double>() == doctest::Approx(h2[e].at("val_ade").get<double>()).epsilon(1e-6));
      }
    }
    CHECK(resumed.at("methods").at("cnn_joint").at("ade").get<double>() ==
          doctest::Approx(straight.at("methods").at("cnn_joint").at("ade").get<double>()).epsilon(1e-6));
    // Another member count is other settings.
    s.ensemble = 3;
    CHECK_THROWS_WITH_AS(tt::RunTrain(s, log), doctest::Contains("other data or settings"), std::runtime_error);
    fs::remove_all(dir);
  }

  TEST_CASE("resuming a run continues its epochs and matches an uninterrupted run") {
    const fs::path dir = TempDir("resume");
    const std::string tracks = WriteSyntheticTracks(dir);
    tt::TrainSettings s = TinySettings(tracks, (dir / "a").string());
    s.strategies = {tt::CnnStrategy::kJoint};
    s.plots = false;
    s.cnn.patience = 100;
    std::ostringstream log;
    tt::RunTrain(s, log);
    const std::string ckpt = (dir / "a" / "cnn_joint.ckpt").string();
    CHECK(tt::LoadCheckpoint(ckpt).header.at("epochs_done") == 2);
    s.cnn.epochs = 4;
    s.resume = true;
    tt::RunTrain(s, log);
    const tt::CnnCheckpoint resumed = tt::LoadCheckpoint(ckpt, true);
    CHECK(resumed.header.at("epochs_done") == 4);
    REQUIRE(resumed.header.at("nets")[0].at("history").size() == 4);

    tt::TrainSettings fresh = s;
    fresh.resume = false;
    fresh.out = (dir / "b").string();
    tt::RunTrain(fresh, log);
    const tt::CnnCheckpoint straight = tt::LoadCheckpoint((dir / "b" / "cnn_joint.ckpt").string(), true);
    const auto& h1 = resumed.header.at("nets")[0].at("history");
    const auto& h2 = straight.header.at("nets")[0].at("history");
    for (size_t e = 0; e < 4; ++e) {
      CHECK(h1[e].at("val_mse").get<double>() == doctest::Approx(h2[e].at("val_mse").get<double>()).epsilon(1e-6));
    }
    // A resume with other settings is refused.
    s.cnn.lr = 5e-4f;
    CHECK_THROWS_WITH_AS(tt::RunTrain(s, log), doctest::Contains("other data or settings"), std::runtime_error);
    // A corrupt checkpoint is reported, not half-read.
    std::string bytes;
    {
      std::ifstream in(ckpt, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    tf::WriteFileAtomically(ckpt, bytes.substr(0, bytes.size() / 2));
    CHECK_THROWS_AS(tt::LoadCheckpoint(ckpt), std::runtime_error);
    fs::remove_all(dir);
  }

  TEST_CASE("the iterative forecaster re-takes its reference at every rolled-out step") {
    // A 1-step "network" that predicts zero in normalised units: with relative normalisation and
    // output mean m, each step adds m to the last position, so the forecast is last + k m.
    trajcast::nn::CnnConfig cfg;
    cfg.filters = {2};
    cfg.dense = {};
    cfg.input_steps = 3;
    cfg.output_steps = 1;
    trajcast::nn::Cnn net(cfg, 1);
    for (auto& p : net.Parameters()) std::fill(p.data, p.data + p.size, 0.0f);
    tt::CnnForecaster f;
    f.strategy = tt::CnnStrategy::kIterative;
    f.alpha = 3;
    f.beta = 6;
    f.normalization.relative_to_last = true;
    f.normalization.output_mean = {2.0f, -1.0f};
    f.nets.push_back(net);
    f.first_step = {0};
    tt::Matrix past(1, 6);
    past << 10, 20, 11, 19, 12, 18;
    const tt::Matrix out = f.Predict(past);
    REQUIRE(out.cols() == 6);
    for (int k = 0; k < 3; ++k) {
      CHECK(out(0, 2 * k) == doctest::Approx(12 + 2.0 * (k + 1)));
      CHECK(out(0, 2 * k + 1) == doctest::Approx(18 - 1.0 * (k + 1)));
    }
  }
}
