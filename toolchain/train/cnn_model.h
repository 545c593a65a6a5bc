// The paper's CNN under its three strategies, trained on windows with early stopping, saved as a
// resumable checkpoint (DIR/cnn_<strategy>.ckpt).
//
//   joint:       one network, alpha past steps -> all horizon steps.
//   independent: `blocks` networks; network b predicts steps [b*len, b*len + len_b) of the
//                horizon (len = ceil(horizon / blocks)), each from the same alpha past steps.
//   iterative:   one network, alpha past steps -> the next step; rolled out over the horizon,
//                each prediction appended and the oldest step dropped. The normalisation reference
//                (the last position of the window) is re-taken at every step, as the runtime does,
//                and the network is trained on every one-step sub-window of the training windows
//                (past steps [o, o+alpha), target o+alpha) with that same reference.
//
// Normalisation: one formats::NormalizationSpec per model (the model file's), fitted on the
// training samples of that strategy (dataset.h).
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_CNN_MODEL_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_CNN_MODEL_H_

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "formats/model_file.h"
#include "toolchain/nn/cnn.h"
#include "toolchain/train/dataset.h"

namespace trajcast::train {

// The runtime's strategy enum (the schema's, see formats/model_file.h), and its names.
using CnnStrategy = trajcast::Strategy;
using formats::ParseStrategy;  // throws naming the valid choices
using formats::StrategyName;   // "joint", "independent", "iterative"

// A trained forecaster: its networks and how to run them.
struct CnnForecaster {
  CnnStrategy strategy = CnnStrategy::kJoint;
  uint32_t alpha = 25, beta = 50;
  formats::NormalizationSpec normalization;
  ResidualBase residual;  // the output is a residual on this base (dataset.h)
  std::vector<nn::Cnn> nets;
  std::vector<uint32_t> first_step;  // per network, into the horizon

  uint32_t horizon() const { return beta - alpha; }
  bool box_inputs() const { return normalization.input_mean.size() == 4; }
  // past [n][2*alpha] pixels (and box [n][2*alpha] (w, h) pixels, required with box inputs,
  // ignored without) -> [n][2*horizon] pixels.
  Matrix Predict(const Matrix& past, const Matrix& box = Matrix()) const;
  // Networks, strategy, alpha, beta, normalisation (provenance left for the caller).
  formats::ModelSpec ToModelSpec() const;
};

// Same as CnnForecaster::Predict on borrowed networks (the trainer validates its current ones).
Matrix PredictWith(CnnStrategy strategy, uint32_t alpha, uint32_t horizon,
                   const formats::NormalizationSpec& norm, const ResidualBase& residual,
                   const std::vector<const nn::Cnn*>& nets,
                   const std::vector<uint32_t>& first_step, const Matrix& past, const Matrix& box = Matrix());

// --loss: the training loss and the output normalisation it goes with.
//   kPerAxis:   MSE on outputs standardised per axis (x and y each by its own std).
//   kIsotropic: MSE on outputs scaled by one std for x and y: the pixel MSE over a constant.
//   kAde:       the isotropic normalisation, and the mean Euclidean step error in pixels
//               (nn::LossKind::kAde with the output std as scale): the ADE metric itself.
enum class CnnLoss { kPerAxis, kIsotropic, kAde };
// --select: the validation metric of early stopping, of the kept best epoch and of the
// --ensemble best member, both in pixels through the evaluation's forecast path.
enum class CnnSelect { kMse, kAde };
// --head-init: how the head (the last Dense) starts. kUniform: PyTorch's default, as every other
// layer. kZero: ZeroResidualHead (the network's output starts as exactly its residual base).
// kAuto: kZero with the constant-velocity residual, else kUniform.
enum class HeadInit { kAuto, kZero, kUniform };

struct CnnTrainOptions {
  nn::CnnConfig cnn;     // filters, kernel, dense, activation, pool; steps are set per strategy
  bool relative = true;  // --normalize relative (else raw pixels)
  uint32_t epochs = 30;
  uint32_t batch = 3;
  float lr = 1e-4f;
  uint32_t patience = 8;   // epochs without a validation improvement before a network stops
  CnnSelect select = CnnSelect::kMse;  // what "improvement" means (the paper's row keeps MSE)
  uint32_t blocks = 5;     // independent strategy
  uint32_t report_block = 5;
  uint64_t seed = 1;
  uint32_t threads = 0;    // 0: all cores
  // Iterative strategy: one-step samples drawn per training window and epoch (distinct random
  // offsets, re-drawn every epoch); 0 = all beta - alpha of them. Keeps an epoch's cost near the
  // other strategies' instead of 25 times it.
  uint32_t iterative_offsets = 5;
  // The better forecaster's options (each off in the paper's configuration):
  ResidualBase residual;        // output as a residual on constant velocity (dataset.h)
  CnnLoss loss = CnnLoss::kPerAxis;
  HeadInit head_init = HeadInit::kUniform;
  bool ZeroHead() const {
    return head_init == HeadInit::kZero || (head_init == HeadInit::kAuto && residual.constant_velocity);
  }
  float weight_decay = 0;       // AdamW's decoupled decay
  bool flip = false;            // add every training window mirrored left-right (x -> 2 x_last - x;
                                // w, h unchanged)
  bool box_inputs = false;      // --inputs xywh: box width and height as 2 more input channels
                                // (TrainData's *_box); not with the iterative strategy
};

// The loss the networks train on: MSE in normalised units, or ADE in pixels (nn::LossSpec).
nn::LossSpec TrainingLoss(CnnLoss loss, const formats::NormalizationSpec& norm);

// Head weights 0 and bias -output_mean[c] / output_std[c] per coordinate c, so the network's
// denormalised output (out * output_std + output_mean) is 0 for every input, up to float rounding:
// with the constant-velocity residual the untrained network forecasts constant velocity itself,
// and a residual grows only where the data pull it (issue #21: a free bias, the training mean of
// all 25 steps' residuals, cost step 1 about 0.1 px against constant velocity). The hidden layers
// keep their random start: after the first update the head's weights are no longer 0 and pass
// gradients back to them.
void ZeroResidualHead(const formats::NormalizationSpec& norm, nn::Cnn* net);

// One epoch of one network: mean training loss (the training loss's units: normalised for MSE,
// pixels for ADE; mean of batch losses weighted by batch size), the validation loss in the same
// units, and the validation forecast errors, MSE in px^2 and ADE in px (for the iterative
// strategy: of the rolled-out horizon), with the MSE's per-block breakdown.
struct EpochRecord {
  double train_loss = 0, val_loss = 0, val_mse = 0, val_ade = 0, seconds = 0;
  std::vector<double> val_block_mse;
};

// Called after every batch and every epoch (for the progress bar).
struct ProgressInfo {
  std::string label;  // "joint", "independent", "iterative"
  uint32_t epoch = 0, epochs = 0;  // 1-based epoch in progress
  size_t batch = 0, batches = 0;   // of this epoch, over all networks still training
  double running_loss = 0;         // this epoch so far
  double last_val_mse = -1;        // of the previous epoch, -1 before the first
  double last_val_ade = -1;
  double elapsed_seconds = 0, eta_seconds = -1;
  bool epoch_done = false;
};
using ProgressFn = std::function<void(const ProgressInfo&)>;

struct TrainData {
  Matrix train_past, train_future, val_past, val_future;  // pixels
  Matrix train_box, val_box;  // [n][2*alpha] (w, h) of the past steps, pixels; used with box_inputs
};

struct CnnTrainResult {
  CnnForecaster best;      // the networks at their best validation epoch
  nlohmann::json header;   // what the checkpoint's header holds (history, best epochs, ...)
  double seconds = 0;      // training time of this invocation
  bool resumed = false;
};

// Trains (or resumes from `checkpoint_path` when resume is set and the file exists), writing the
// checkpoint atomically after every epoch. `run_info` (settings, fingerprint, test inputs) is
// stored in the header; on resume its "fingerprint" must equal the stored one.
CnnTrainResult TrainCnn(CnnStrategy strategy, const CnnTrainOptions& options, const TrainData& data,
                        const std::string& checkpoint_path, const nlohmann::json& run_info, bool resume,
                        const ProgressFn& progress);

// ---- the checkpoint container (checkpoint.cc) ----
// "TCCK", version, JSON header, then per network what resuming needs and no more: the best
// network's parameters (none when they equal the current network's; no Adam state, it is only
// evaluated and exported) and the current network in nn::Cnn's own format (parameters, Adam
// moments and step), absent once that network has stopped early. Version-1 files (both sets
// in full) are still read. The header's "nets"[i]."config" describes network i.
struct CnnCheckpoint {
  nlohmann::json header;
  CnnForecaster best;
  // Empty when loaded with with_current = false; else one per network (a copy of the best one
  // where the file holds none).
  std::vector<nn::Cnn> current;
};
void SaveCheckpoint(const std::string& path, const CnnCheckpoint& ckpt);
// The same from borrowed networks (the trainer's); a null current network is stored as absent.
void SaveCheckpoint(const std::string& path, const nlohmann::json& header, const std::vector<const nn::Cnn*>& best,
                    const std::vector<const nn::Cnn*>& current);
CnnCheckpoint LoadCheckpoint(const std::string& path, bool with_current = false);
// Rewrites the header of an existing checkpoint (e.g. to add the test metrics), atomically.
void UpdateCheckpointHeader(const std::string& path, const nlohmann::json& header);

// The header's JSON of a normalisation and of a network configuration ("nets"[i]."config").
nlohmann::json NormalizationToJson(const formats::NormalizationSpec& n);
formats::NormalizationSpec NormalizationFromJson(const nlohmann::json& j);
nlohmann::json CnnConfigToJson(const nn::CnnConfig& c);
nn::CnnConfig CnnConfigFromJson(const nlohmann::json& j);

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_CNN_MODEL_H_
