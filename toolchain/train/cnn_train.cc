// TrainCnn (cnn_model.h): the training loop of one strategy's networks, with early stopping per
// network and a checkpoint after every epoch.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>

#include "toolchain/train/cnn_model.h"
#include "toolchain/train/metrics.h"
#include "toolchain/train/windows.h"

namespace trajcast::train {
namespace {

using Index = Eigen::Index;
using Json = nlohmann::json;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Columns [2*first, 2*(first+steps)) of m.
Matrix Cols(const Matrix& m, uint32_t first, uint32_t steps) {
  return m.middleCols(2 * static_cast<Index>(first), 2 * static_cast<Index>(steps));
}

// Iterative: one-step samples from every offset o of every window: past [o, o+alpha), target
// o+alpha, from a series [n][2*beta].
void OneStepSamples(const Matrix& series, uint32_t alpha, uint32_t horizon, Matrix* past, Matrix* next) {
  const Index n = series.rows();
  past->resize(n * horizon, 2 * static_cast<Index>(alpha));
  next->resize(n * horizon, 2);
  for (Index r = 0; r < n; ++r) {
    for (uint32_t o = 0; o < horizon; ++o) {
      const Index row = r * horizon + o;
      past->row(row) = series.row(r).segment(2 * static_cast<Index>(o), 2 * static_cast<Index>(alpha));
      next->row(row) = series.row(r).segment(2 * static_cast<Index>(o + alpha), 2);
    }
  }
}

uint64_t MixSeed(uint64_t a, uint64_t b) {
  uint64_t s = a ^ (b * 0x9E3779B97F4A7C15ull);
  return SplitMix64(&s);
}

// Every training window and, with flip, its left-right mirror about its last observed x (boxes
// keep their width and height).
void AddFlipped(uint32_t alpha, bool box, Matrix* series, Matrix* boxes) {
  Matrix flipped = *series;
  for (Index r = 0; r < flipped.rows(); ++r) {
    const float x0 = (*series)(r, 2 * (static_cast<Index>(alpha) - 1));
    for (Index k = 0; k < flipped.cols(); k += 2) flipped(r, k) = 2.0f * x0 - (*series)(r, k);
  }
  Matrix both(2 * series->rows(), series->cols());
  both << *series, flipped;
  series->swap(both);
  if (box) {
    Matrix doubled(2 * boxes->rows(), boxes->cols());
    doubled << *boxes, *boxes;
    boxes->swap(doubled);
  }
}

// One network of the strategy and its training state.
struct NetJob {
  uint32_t first_step = 0, steps = 0;
  Matrix in, tgt;          // training samples, normalised
  Matrix val_in, val_tgt;  // validation samples, normalised (one-step ones for iterative)
  std::unique_ptr<nn::Cnn> current, best;
  double best_val = std::numeric_limits<double>::infinity();  // of the --select metric
  double best_val_mse = best_val, best_val_ade = best_val;    // both at the best epoch
  int best_epoch = -1;
  uint32_t bad_epochs = 0;
  bool stopped = false;
  Json history = Json::array();
};

class CnnTrainer {
 public:
  CnnTrainer(CnnStrategy strategy, const CnnTrainOptions& options, const TrainData& data, const std::string& path,
             const ProgressFn& progress)
      : strategy_(strategy), o_(options), data_(data), path_(path), progress_(progress),
        alpha_(static_cast<uint32_t>(data.train_past.cols() / 2)),
        horizon_(static_cast<uint32_t>(data.train_future.cols() / 2)) {}

  CnnTrainResult Run(const Json& run_info, bool resume);

 private:
  bool Iterative() const { return strategy_ == CnnStrategy::kIterative; }
  bool SampledOffsets() const {
    return Iterative() && o_.iterative_offsets > 0 && o_.iterative_offsets < horizon_;
  }
  void CheckInputs() const;
  void PrepareSamples();
  void MakeJobs();
  void StartHeader(const Json& run_info);
  void Resume(const Json& run_info);
  void Initialise();
  void WriteCheckpoint(bool done);
  void Epoch(uint32_t epoch);
  std::vector<size_t> EpochOrder(const NetJob& j, uint64_t epoch_seed) const;
  // Trains j on one epoch's batches; returns the mean training loss.
  double TrainBatches(NetJob& j, const std::vector<size_t>& order, uint32_t epoch, ProgressInfo* info);
  // The validation record of j after an epoch, and early stopping.
  EpochRecord Validate(NetJob& j, uint32_t epoch, double train_loss, double t_epoch);
  const char* SelectName() const { return o_.select == CnnSelect::kAde ? "ade" : "mse"; }

  const CnnStrategy strategy_;
  const CnnTrainOptions& o_;
  const TrainData& data_;
  const std::string& path_;
  const ProgressFn& progress_;
  const uint32_t alpha_, horizon_;
  const bool box_ = o_.box_inputs;
  Matrix train_past_;  // the training windows (with flip: and their mirrors)
  Matrix v_box_;
  formats::NormalizationSpec norm_;
  nn::LossSpec loss_;  // the training loss (TrainingLoss of o_.loss and norm_)
  Matrix in_, tgt_, val_in_, val_tgt_;
  std::vector<NetJob> jobs_;
  Json header_;
  uint32_t epochs_done_ = 0, first_epoch_ = 0;
  bool resumed_ = false;
  double t_loop_ = 0;
};

void CnnTrainer::CheckInputs() const {
  if (o_.epochs == 0 || o_.batch == 0) throw std::runtime_error("epochs and batch must be >= 1");
  if (data_.train_past.rows() == 0 || data_.val_past.rows() == 0) throw std::runtime_error("no training or validation windows");
  if (box_ && Iterative()) {
    throw std::runtime_error("iterative: box inputs (--inputs xywh) cannot be used: the rollout appends positions "
                             "only, never box sizes (use --inputs xy or another strategy)");
  }
  if (box_ && (data_.train_box.rows() != data_.train_past.rows() || data_.train_box.cols() != data_.train_past.cols() ||
               data_.val_box.rows() != data_.val_past.rows() || data_.val_box.cols() != data_.val_past.cols())) {
    throw std::runtime_error("box inputs: the training data carry no box sizes");
  }
}

// Samples and normalisation of this strategy.
void CnnTrainer::PrepareSamples() {
  const uint32_t beta = alpha_ + horizon_;
  Matrix train_box = box_ ? data_.train_box : Matrix();
  Matrix train_series(data_.train_past.rows(), 2 * static_cast<Index>(beta));
  train_series << data_.train_past, data_.train_future;
  Matrix val_series(data_.val_past.rows(), 2 * static_cast<Index>(beta));
  val_series << data_.val_past, data_.val_future;
  if (o_.flip) AddFlipped(alpha_, box_, &train_series, &train_box);
  train_past_ = train_series.leftCols(2 * static_cast<Index>(alpha_));
  const Matrix train_future = train_series.rightCols(2 * static_cast<Index>(horizon_));
  Matrix s_past, s_future, v_past, v_future;
  if (Iterative()) {
    OneStepSamples(train_series, alpha_, horizon_, &s_past, &s_future);
    OneStepSamples(val_series, alpha_, horizon_, &v_past, &v_future);
  } else {
    s_past = train_past_;
    s_future = train_future;
    v_past = data_.val_past;
    v_future = data_.val_future;
  }
  const ResidualBase& residual = o_.residual;
  v_box_ = box_ ? data_.val_box : Matrix();
  norm_ = FitNormalization(o_.relative, s_past, s_future, residual, o_.loss != CnnLoss::kPerAxis, train_box);
  loss_ = TrainingLoss(o_.loss, norm_);
  in_ = NormalizeInputs(norm_, s_past, train_box);
  tgt_ = NormalizeTargets(norm_, s_past, s_future, residual);
  val_in_ = NormalizeInputs(norm_, v_past, v_box_);
  val_tgt_ = NormalizeTargets(norm_, v_past, v_future, residual);
}

void CnnTrainer::MakeJobs() {
  if (strategy_ == CnnStrategy::kIndependent) {
    if (o_.blocks == 0 || o_.blocks > horizon_) throw std::runtime_error("--blocks must be in [1, horizon]");
    const uint32_t len = (horizon_ + o_.blocks - 1) / o_.blocks;
    for (uint32_t first = 0; first < horizon_; first += len) {
      NetJob j;
      j.first_step = first;
      j.steps = std::min(len, horizon_ - first);
      jobs_.push_back(std::move(j));
    }
  } else {
    NetJob j;
    j.steps = Iterative() ? 1 : horizon_;
    jobs_.push_back(std::move(j));
  }
  for (NetJob& j : jobs_) {
    j.in = in_;
    j.val_in = val_in_;
    if (strategy_ == CnnStrategy::kIndependent) {
      j.tgt = Cols(tgt_, j.first_step, j.steps);
      j.val_tgt = Cols(val_tgt_, j.first_step, j.steps);
    } else {
      j.tgt = tgt_;
      j.val_tgt = val_tgt_;
    }
  }
}

void CnnTrainer::StartHeader(const Json& run_info) {
  header_["format"] = "trajcast-cnn-checkpoint";
  header_["strategy"] = StrategyName(strategy_);
  header_["alpha"] = alpha_;
  header_["beta"] = alpha_ + horizon_;
  header_["normalization"] = NormalizationToJson(norm_);
  header_["inputs"] = box_ ? "xywh" : "xy";
  header_["residual"] = {{"base", o_.residual.constant_velocity ? "constant_velocity" : "none"},
                         {"velocity_span", o_.residual.velocity_span}};
  header_["select"] = SelectName();
  for (const auto& [k, v] : run_info.items()) header_[k] = v;
}

void CnnTrainer::Resume(const Json& run_info) {
  CnnCheckpoint ck = LoadCheckpoint(path_, true);
  if (ck.header.value("fingerprint", Json()) != run_info.value("fingerprint", Json())) {
    throw std::runtime_error(path_ + ": was written with other data or settings; cannot --resume "
                             "(delete it or train into another --out)");
  }
  if (ck.current.size() != jobs_.size() || ck.best.nets.size() != jobs_.size()) {
    throw std::runtime_error(path_ + ": network count differs; cannot --resume");
  }
  // Checkpoints from before --select chose on validation MSE.
  if (ck.header.value("select", std::string("mse")) != SelectName()) {
    throw std::runtime_error(path_ + ": chose its best epoch on validation " + ck.header.value("select", std::string("mse")) +
                             ", not " + SelectName() + "; cannot --resume with another --select");
  }
  const Json& nets = ck.header.at("nets");
  auto value = [](const Json& n, const char* key) {
    return !n.contains(key) || n.at(key).is_null() ? std::numeric_limits<double>::infinity() : n.at(key).get<double>();
  };
  for (size_t i = 0; i < jobs_.size(); ++i) {
    NetJob& j = jobs_[i];
    j.current = std::make_unique<nn::Cnn>(std::move(ck.current[i]));
    j.best = std::make_unique<nn::Cnn>(std::move(ck.best.nets[i]));
    j.best_val_mse = value(nets[i], "best_val_mse");
    j.best_val_ade = value(nets[i], "best_val_ade");
    j.best_val = o_.select == CnnSelect::kAde ? j.best_val_ade : j.best_val_mse;
    j.best_epoch = nets[i].at("best_epoch");
    j.bad_epochs = nets[i].at("bad_epochs");
    j.stopped = nets[i].at("stopped");
    j.history = nets[i].at("history");
  }
  epochs_done_ = ck.header.at("epochs_done");
  resumed_ = true;
}

void CnnTrainer::Initialise() {
  for (size_t i = 0; i < jobs_.size(); ++i) {
    nn::CnnConfig cfg = o_.cnn;
    cfg.input_steps = alpha_;
    cfg.input_channels = box_ ? 4 : 2;
    cfg.output_steps = jobs_[i].steps;
    jobs_[i].current = std::make_unique<nn::Cnn>(cfg, MixSeed(o_.seed, 100 * static_cast<uint64_t>(strategy_) + i));
    if (o_.ZeroHead()) ZeroResidualHead(norm_, jobs_[i].current.get());
    jobs_[i].best = std::make_unique<nn::Cnn>(*jobs_[i].current);
  }
}

void CnnTrainer::WriteCheckpoint(bool done) {
  Json nets = Json::array();
  for (const auto& j : jobs_) {
    nets.push_back({{"first_step", j.first_step}, {"output_steps", j.steps}, {"best_val_mse", j.best_val_mse},
                    {"best_val_ade", j.best_val_ade}, {"best_epoch", j.best_epoch}, {"bad_epochs", j.bad_epochs}, {"stopped", j.stopped},
                    {"history", j.history}, {"config", CnnConfigToJson(j.current->config())}});
  }
  header_["nets"] = nets;
  header_["epochs_done"] = epochs_done_;
  header_["epochs"] = o_.epochs;
  header_["done"] = done;
  std::vector<const nn::Cnn*> best, current;
  for (const auto& j : jobs_) {
    best.push_back(j.best.get());
    current.push_back(j.stopped ? nullptr : j.current.get());  // a stopped network never trains again
  }
  SaveCheckpoint(path_, header_, best, current);
}

CnnTrainResult CnnTrainer::Run(const Json& run_info, bool resume) {
  const double t_start = Now();
  CheckInputs();
  PrepareSamples();
  MakeJobs();
  StartHeader(run_info);
  if (resume && std::filesystem::exists(path_)) {
    Resume(run_info);
  } else {
    Initialise();
  }
  for (auto& j : jobs_) j.current->set_num_threads(o_.threads);
  t_loop_ = Now();
  first_epoch_ = epochs_done_;
  for (uint32_t epoch = epochs_done_ + 1; epoch <= o_.epochs; ++epoch) {
    const bool any_active = std::any_of(jobs_.begin(), jobs_.end(), [](const NetJob& j) { return !j.stopped; });
    if (!any_active) break;
    Epoch(epoch);
  }
  WriteCheckpoint(true);

  CnnTrainResult result;
  result.best.strategy = strategy_;
  result.best.alpha = alpha_;
  result.best.beta = alpha_ + horizon_;
  result.best.normalization = norm_;
  result.best.residual = o_.residual;
  for (auto& j : jobs_) {
    result.best.first_step.push_back(j.first_step);
    result.best.nets.push_back(*j.best);
  }
  result.header = header_;
  result.seconds = Now() - t_start;
  result.resumed = resumed_;
  return result;
}

void CnnTrainer::Epoch(uint32_t epoch) {
  size_t total_batches = 0;
  for (const auto& j : jobs_) {
    if (j.stopped) continue;
    size_t samples = static_cast<size_t>(j.in.rows());
    if (SampledOffsets()) samples = static_cast<size_t>(train_past_.rows()) * o_.iterative_offsets;
    total_batches += (samples + o_.batch - 1) / o_.batch;
  }
  ProgressInfo info;
  info.label = StrategyName(strategy_);
  info.epoch = epoch;
  info.epochs = o_.epochs;
  info.batches = total_batches;
  const double t_epoch = Now();
  EpochRecord last;
  for (size_t ji = 0; ji < jobs_.size(); ++ji) {
    NetJob& j = jobs_[ji];
    if (j.stopped) continue;
    const uint64_t epoch_seed = MixSeed(MixSeed(o_.seed, epoch), 1000 * static_cast<uint64_t>(strategy_) + ji);
    const double train_loss = TrainBatches(j, EpochOrder(j, epoch_seed), epoch, &info);
    last = Validate(j, epoch, train_loss, t_epoch);
  }
  epochs_done_ = epoch;
  WriteCheckpoint(false);
  if (progress_) {
    info.epoch_done = true;
    info.last_val_mse = last.val_mse;
    info.last_val_ade = last.val_ade;
    info.elapsed_seconds = Now() - t_loop_;
    const double per_epoch = info.elapsed_seconds / static_cast<double>(epoch - first_epoch_);
    info.eta_seconds = per_epoch * static_cast<double>(o_.epochs - epoch);
    progress_(info);
  }
}

std::vector<size_t> CnnTrainer::EpochOrder(const NetJob& j, uint64_t epoch_seed) const {
  std::vector<size_t> order;
  if (SampledOffsets()) {
    // K distinct offsets per window, re-drawn every epoch.
    std::vector<size_t> offsets(horizon_);
    for (Index w = 0; w < train_past_.rows(); ++w) {
      for (size_t o = 0; o < offsets.size(); ++o) offsets[o] = o;
      SeededShuffle(&offsets, MixSeed(epoch_seed, static_cast<uint64_t>(w) + 1));
      for (uint32_t k = 0; k < o_.iterative_offsets; ++k) order.push_back(static_cast<size_t>(w) * horizon_ + offsets[k]);
    }
  } else {
    order.resize(static_cast<size_t>(j.in.rows()));
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  }
  SeededShuffle(&order, epoch_seed);
  return order;
}

double CnnTrainer::TrainBatches(NetJob& j, const std::vector<size_t>& order, uint32_t epoch, ProgressInfo* info) {
  nn::AdamOptions adam;
  adam.lr = o_.lr;
  adam.weight_decay = o_.weight_decay;
  double loss_sum = 0;
  size_t seen = 0;
  Matrix bx, by;
  for (size_t start = 0; start < order.size(); start += o_.batch) {
    const size_t b = std::min<size_t>(o_.batch, order.size() - start);
    bx.resize(static_cast<Index>(b), j.in.cols());
    by.resize(static_cast<Index>(b), j.tgt.cols());
    for (size_t k = 0; k < b; ++k) {
      bx.row(static_cast<Index>(k)) = j.in.row(static_cast<Index>(order[start + k]));
      by.row(static_cast<Index>(k)) = j.tgt.row(static_cast<Index>(order[start + k]));
    }
    const float loss = j.current->TrainStep(bx, by, adam, loss_);
    if (!std::isfinite(loss)) {
      throw std::runtime_error(std::string(StrategyName(strategy_)) + ": training loss is not finite at epoch " +
                               std::to_string(epoch) + " (lower --lr or use --normalize relative)");
    }
    loss_sum += static_cast<double>(loss) * static_cast<double>(b);
    seen += b;
    ++info->batch;
    if (progress_ && (info->batch % 16 == 0 || info->batch == info->batches)) {
      info->running_loss = loss_sum / static_cast<double>(seen);
      const double done_frac = (static_cast<double>(epoch - 1 - first_epoch_) +
                                static_cast<double>(info->batch) / static_cast<double>(info->batches));
      info->elapsed_seconds = Now() - t_loop_;
      info->eta_seconds = done_frac > 0 ? info->elapsed_seconds / done_frac *
                                              (static_cast<double>(o_.epochs - first_epoch_) - done_frac)
                                        : -1;
      progress_(*info);
    }
  }
  return loss_sum / static_cast<double>(seen);
}

EpochRecord CnnTrainer::Validate(NetJob& j, uint32_t epoch, double train_loss, double t_epoch) {
  EpochRecord rec;
  rec.train_loss = train_loss;
  rec.val_loss = j.current->Loss(j.val_in, j.val_tgt, loss_);
  // The forecast path of the evaluation (PredictWith, ComputeMetrics), in pixels.
  if (strategy_ == CnnStrategy::kIndependent) {
    const Matrix p = DenormalizeOutputs(norm_, data_.val_past, j.current->Forward(j.val_in), o_.residual, j.first_step);
    const Metrics m = ComputeMetrics(p, Cols(data_.val_future, j.first_step, j.steps), j.steps);
    rec.val_mse = m.mse;
    rec.val_ade = m.ade;
    rec.val_block_mse = {m.mse};
  } else {
    const Matrix p =
        PredictWith(strategy_, alpha_, horizon_, norm_, o_.residual, {j.current.get()}, {0}, data_.val_past, v_box_);
    const Metrics m = ComputeMetrics(p, data_.val_future, o_.report_block);
    rec.val_mse = m.mse;
    rec.val_ade = m.ade;
    rec.val_block_mse = m.block_mse;
  }
  rec.seconds = Now() - t_epoch;
  if (!std::isfinite(rec.val_mse)) rec.val_mse = std::numeric_limits<double>::infinity();
  if (!std::isfinite(rec.val_ade)) rec.val_ade = std::numeric_limits<double>::infinity();
  const double score = o_.select == CnnSelect::kAde ? rec.val_ade : rec.val_mse;
  if (score < j.best_val) {
    j.best_val = score;
    j.best_val_mse = rec.val_mse;
    j.best_val_ade = rec.val_ade;
    j.best_epoch = static_cast<int>(epoch);
    j.bad_epochs = 0;
    *j.best = *j.current;
  } else if (++j.bad_epochs >= o_.patience) {
    j.stopped = true;
  }
  j.history.push_back({{"epoch", epoch}, {"train_loss", rec.train_loss}, {"val_loss", rec.val_loss},
                       {"val_mse", std::isfinite(rec.val_mse) ? Json(rec.val_mse) : Json(nullptr)},
                       {"val_ade", std::isfinite(rec.val_ade) ? Json(rec.val_ade) : Json(nullptr)},
                       {"val_block_mse", rec.val_block_mse}});
  return rec;
}

}  // namespace

CnnTrainResult TrainCnn(CnnStrategy strategy, const CnnTrainOptions& options, const TrainData& data,
                        const std::string& checkpoint_path, const Json& run_info, bool resume,
                        const ProgressFn& progress) {
  return CnnTrainer(strategy, options, data, checkpoint_path, progress).Run(run_info, resume);
}

}  // namespace trajcast::train
