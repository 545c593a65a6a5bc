// Pieces of `train` / `eval` shared by run.cc, settings.cc, tables.cc and plots.cc (internal to
// trajcast_train; the API is run.h).
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_RUN_INTERNAL_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_RUN_INTERNAL_H_

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "toolchain/train/cnn_model.h"
#include "toolchain/train/metrics.h"
#include "toolchain/train/windows.h"

namespace trajcast::train::internal {

using Json = nlohmann::json;

// ---- settings.cc
// What must not change for --resume: everything but epochs, patience, threads, strategies.
Json Fingerprint(const Json& settings, const std::string& sha);

// ---- tables.cc
std::string BlockLabel(uint32_t alpha, uint32_t first, uint32_t last);  // "t25-30"
std::vector<std::string> BlockLabels(uint32_t alpha, uint32_t horizon, uint32_t block);

struct Evaluated {  // one method on the test windows
  Matrix pred;
  Metrics metrics;
  double seconds = 0;
};
Json MethodJson(const Evaluated& e);
// best_method, and the independent CNN's block_mse_sum.
void FinishReport(Json* report, const std::map<std::string, Evaluated>& results);

// ---- plots.cc (each appends the paths it wrote to *written)
// learning_<strategy>.png, and fig4b_joint_blocks.png or fig5_independent.png, from a checkpoint header.
void PlotLearning(const std::string& dir, const std::string& strategy, const Json& header,
                  std::vector<std::string>* written);
// learning_curves.png: validation MSE in pixels of every strategy (Fig. 4a analogue).
void PlotStrategies(const std::string& dir, const std::map<std::string, Json>& headers,
                    std::vector<std::string>* written);
// error_vs_horizon.png from a report.
void PlotErrorVsHorizon(const std::string& dir, const Json& report, std::vector<std::string>* written);
// fig3_trajectory.png: one test window, past / truth / every forecast (rows of 2*horizon).
void PlotTrajectory(const std::string& dir, const Window& w, const std::string& title_suffix, uint32_t alpha,
                    const std::map<std::string, Matrix>& forecasts, std::vector<std::string>* written);

}  // namespace trajcast::train::internal

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_RUN_INTERNAL_H_
