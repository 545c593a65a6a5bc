#include <algorithm>
#include <cmath>
#include <ostream>
#include <filesystem>
#include <stdexcept>

#include "toolchain/train/run.h"
#include "toolchain/train/run_internal.h"

// --flag validation, the settings as JSON, the --resume fingerprint.
namespace trajcast::train {

using internal::Json;
namespace fs = std::filesystem;

void ValidateSettings(const TrainSettings& s) {
  if (s.tracks.empty()) throw std::runtime_error("--tracks is required");
  if (s.out.empty()) throw std::runtime_error("--out is required");
  if (!fs::exists(s.tracks)) throw std::runtime_error("--tracks " + s.tracks + ": no such file");
  if (s.alpha == 0) throw std::runtime_error("--alpha must be at least 1");
  if (s.alpha >= s.beta) {
    throw std::runtime_error("--alpha (" + std::to_string(s.alpha) + ") must be less than --beta (" +
                             std::to_string(s.beta) + ")");
  }
  if (s.alpha < 3) throw std::runtime_error("--alpha must be at least 3 (constant acceleration and Kalman need 3 steps)");
  if (s.stride == 0) throw std::runtime_error("--stride must be at least 1");
  if (s.split.mode == SplitMode::kRandom && s.stride < s.beta) {
    throw std::runtime_error("--split random with --stride " + std::to_string(s.stride) + " < beta " +
                             std::to_string(s.beta) + ": overlapping windows of one track would straddle train and "
                             "test; use --split random --stride " + std::to_string(s.beta) +
                             " (= --beta), or --split sequence (or --folds), which needs windows from at least 3 sequences");
  }
  if (s.folds == 1) throw std::runtime_error("--folds must be at least 2 (or 0 for one split)");
  if (s.folds >= 2 && s.split.mode == SplitMode::kRandom) {
    throw std::runtime_error("--folds splits by sequence; drop --split random");
  }
  if (s.folds >= 2 && s.resume) throw std::runtime_error("--resume is not supported with --folds");
  if (s.repeats == 0 || s.repeats > 100) throw std::runtime_error("--repeats must be in [1, 100]");
  if (s.repeats > 1 && s.folds < 2) throw std::runtime_error("--repeats needs --folds K (K >= 2): it repeats the K-fold cross-validation");
  if (s.paper_repeats > s.repeats) {
    throw std::runtime_error("--paper-repeats " + std::to_string(s.paper_repeats) + " exceeds --repeats " +
                             std::to_string(s.repeats) + ": give at most --repeats (or 0 with --no-paper-row)");
  }
  if (s.paper_epochs == 0) throw std::runtime_error("--paper-epochs must be at least 1");
  if (s.ensemble == 0 || s.ensemble > 32) throw std::runtime_error("--ensemble must be in [1, 32]");
  if (s.bootstrap < 100) throw std::runtime_error("--bootstrap needs at least 100 resamples");
  if (s.cnn.residual.constant_velocity) {
    if (!s.cnn.relative) throw std::runtime_error("--residual cv needs --normalize relative");
    if (s.cnn.residual.velocity_span == 0 || s.cnn.residual.velocity_span >= s.alpha) {
      throw std::runtime_error("--velocity-span must be in [1, alpha)");
    }
  }
  if (!(s.cnn.weight_decay >= 0) || !std::isfinite(s.cnn.weight_decay)) {
    throw std::runtime_error("--weight-decay must be >= 0");
  }
  if (s.strategies.empty()) throw std::runtime_error("--strategy: nothing to train");
  if (!(s.split.test_fraction > 0 && s.split.test_fraction < 1)) throw std::runtime_error("--test-fraction must be in (0, 1)");
  if (!(s.split.val_fraction > 0 && s.split.val_fraction < 1)) throw std::runtime_error("--val-fraction must be in (0, 1)");
  if (s.cnn.epochs == 0) throw std::runtime_error("--epochs must be at least 1");
  if (s.cnn.batch == 0) throw std::runtime_error("--batch must be at least 1");
  if (!(s.cnn.lr > 0) || !std::isfinite(s.cnn.lr)) throw std::runtime_error("--lr must be positive");
  if (s.cnn.patience == 0) throw std::runtime_error("--patience must be at least 1");
  const uint32_t horizon = s.beta - s.alpha;
  if (s.cnn.blocks == 0 || s.cnn.blocks > horizon) {
    throw std::runtime_error("--blocks must be in [1, beta - alpha = " + std::to_string(horizon) + "]");
  }
  if (s.cnn.cnn.kernel == 0) throw std::runtime_error("--kernel must be at least 1");
  if (s.cnn.cnn.filters.empty() && s.cnn.cnn.pool == nn::Pool::kMax) {
    throw std::runtime_error("--filters none: --pool max needs at least one conv layer (--pool flatten takes none: "
                             "an MLP on the window)");
  }
  for (uint32_t f : s.cnn.cnn.filters) {
    if (f == 0) throw std::runtime_error("--filters: a layer with 0 filters");
  }
  for (uint32_t d : s.cnn.cnn.dense) {
    if (d == 0) throw std::runtime_error("--dense: a layer with 0 units");
  }
  if (s.resume && s.overwrite) throw std::runtime_error("--resume and --overwrite exclude each other");
  if (s.inputs == InputsMode::kXywh &&
      std::find(s.strategies.begin(), s.strategies.end(), CnnStrategy::kIterative) != s.strategies.end()) {
    throw std::runtime_error("--inputs xywh: the iterative strategy cannot take box sizes (its rollout appends "
                             "positions only); use --inputs xy or auto, or another --strategy");
  }
}

const char* InputsName(InputsMode m) { return ChoiceName(kInputsModeNames, m); }

const char* LossJsonName(CnnLoss loss) { return loss == CnnLoss::kPerAxis ? "per_axis" : ChoiceName(kLossNames, loss); }

TrainSettings ResolveInputs(const TrainSettings& s, const std::vector<Window>& windows, std::ostream& out) {
  TrainSettings r = s;
  const bool boxes = WindowsCarryBoxes(windows);
  if (s.inputs == InputsMode::kXywh && !boxes) {
    throw std::runtime_error("--inputs xywh: " + s.tracks + " carries no box sizes (w = h = 0 on every row); "
                             "use --inputs xy");
  }
  r.cnn.box_inputs = s.inputs == InputsMode::kXywh || (s.inputs == InputsMode::kAuto && boxes);
  if (s.inputs == InputsMode::kAuto) {
    out << "inputs: " << (r.cnn.box_inputs ? "x, y, box w, h (the tracks carry box sizes)"
                                           : "x, y (the tracks carry no box sizes)") << "\n";
  }
  return r;
}

Json SettingsToJson(const TrainSettings& s) {
  Json strategies = Json::array();
  for (auto st : s.strategies) strategies.push_back(StrategyName(st));
  return {{"config", s.config},
          {"alpha", s.alpha},
          {"beta", s.beta},
          {"stride", s.stride},
          {"split", ChoiceName(kSplitModeNames, s.split.mode)},
          {"test_fraction", s.split.test_fraction},
          {"val_fraction", s.split.val_fraction},
          {"seed", s.split.seed},
          {"normalize", ChoiceName(kNormalizeNames, s.cnn.relative)},
          {"strategies", strategies},
          {"epochs", s.cnn.epochs},
          {"batch", s.cnn.batch},
          {"lr", s.cnn.lr},
          {"patience", s.cnn.patience},
          {"blocks", s.cnn.blocks},
          {"report_block", s.cnn.report_block},
          {"kernel", s.cnn.cnn.kernel},
          {"filters", s.cnn.cnn.filters},
          {"dense", s.cnn.cnn.dense},
          {"activation", formats::ActivationName(s.cnn.cnn.activation)},
          {"iterative_offsets", s.cnn.iterative_offsets},
          {"threads", s.cnn.threads},
          {"residual", ChoiceName(kResidualNames, s.cnn.residual.constant_velocity)},
          {"velocity_span", s.cnn.residual.velocity_span},
          {"loss", LossJsonName(s.cnn.loss)},
          {"select", ChoiceName(kSelectNames, s.cnn.select)},
          {"pool", ChoiceName(kPoolNames, s.cnn.cnn.pool)},
          {"head_init", s.cnn.ZeroHead() ? "zero" : "uniform"},
          {"weight_decay", s.cnn.weight_decay},
          {"flip", s.cnn.flip},
          {"inputs", s.cnn.box_inputs ? "xywh" : "xy"},
          {"inputs_flag", InputsName(s.inputs)},
          {"folds", s.folds},
          {"repeats", s.repeats},
          {"paper_repeats", PaperRepeats(s)},
          {"paper_row", s.paper_row},
          {"paper_epochs", s.paper_epochs},
          {"ensemble", s.ensemble},
          {"bootstrap", s.bootstrap}};
}

CnnTrainOptions PaperCnnOptions(const CnnTrainOptions& base) {
  CnnTrainOptions o;  // the paper's network and training: CnnTrainOptions' own defaults
  o.relative = false;
  o.batch = 3;
  o.lr = 1e-4f;
  o.epochs = base.epochs;  // the row beside the default caps it (TrainSettings::paper_epochs)
  o.patience = base.patience;
  o.threads = base.threads;
  o.seed = base.seed;
  o.report_block = base.report_block;
  o.blocks = base.blocks;
  return o;
}

TrainSettings PaperSettings(TrainSettings s) {
  const CnnTrainOptions paper = PaperCnnOptions(s.cnn);
  s.cnn = paper;
  s.config = "paper";
  s.inputs = InputsMode::kXy;
  s.split.mode = SplitMode::kRandom;
  s.stride = s.beta;
  s.ensemble = 1;  // the paper trains one network
  return s;
}

namespace internal {

Json Fingerprint(const Json& settings, const std::string& sha) {
  Json f = settings;
  f.erase("epochs");
  f.erase("patience");
  f.erase("threads");
  f.erase("strategies");
  f.erase("bootstrap");
  f.erase("paper_row");
  f.erase("paper_epochs");
  f.erase("paper_repeats");
  // Every member resumes from its own checkpoint (cnn_<s>.member<k>.ckpt); a run of one member
  // may have been written before the field existed.
  if (f.value("ensemble", 1u) == 1u) f.erase("ensemble");
  // Runs before these flags had none of the fields and behaved as their value below, so such a
  // run resumes with them (the checkpoint's own "select" is checked again by the trainer).
  if (f.value("select", "") == "mse") f.erase("select");
  if (f.value("pool", "") == "max") f.erase("pool");
  if (f.value("head_init", "") == "uniform") f.erase("head_init");
  f["tracks_sha256"] = sha;
  return f;
}

}  // namespace internal
}  // namespace trajcast::train
