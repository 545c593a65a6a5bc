// The strategies' forecasts of a trained CNN and its model-file spec.
#include "toolchain/train/cnn_model.h"

#include <stdexcept>

namespace trajcast::train {
namespace {

using Index = Eigen::Index;

}  // namespace

nn::LossSpec TrainingLoss(CnnLoss loss, const formats::NormalizationSpec& norm) {
  nn::LossSpec spec;
  if (loss == CnnLoss::kAde) {
    // The errors are in output-std units: scaled back, the loss is the displacement in pixels.
    spec.kind = nn::LossKind::kAde;
    spec.scale_x = norm.output_std[0];
    spec.scale_y = norm.output_std[1];
  }
  return spec;
}

void ZeroResidualHead(const formats::NormalizationSpec& norm, nn::Cnn* net) {
  std::vector<nn::ParamView> p = net->Parameters();
  const nn::ParamView& w = p.at(p.size() - 2);
  const nn::ParamView& b = p.back();
  if (w.name != "head.weight" || b.name != "head.bias") throw std::logic_error("cnn: the head is not the last layer");
  std::fill(w.data, w.data + w.size, 0.0f);
  for (size_t i = 0; i < b.size; ++i) b.data[i] = -norm.output_mean[i % 2] / norm.output_std[i % 2];
}

Matrix PredictWith(CnnStrategy strategy, uint32_t alpha, uint32_t horizon, const formats::NormalizationSpec& norm,
                   const ResidualBase& residual, const std::vector<const nn::Cnn*>& nets, const std::vector<uint32_t>& first_step,
                   const Matrix& past, const Matrix& box) {
  if (past.cols() != 2 * static_cast<Index>(alpha)) {
    throw std::runtime_error("cnn: expected " + std::to_string(alpha) + " past steps");
  }
  Matrix out(past.rows(), 2 * static_cast<Index>(horizon));
  if (strategy == CnnStrategy::kIterative) {
    // The rollout cannot produce box sizes for the steps it appends.
    if (InputChannels(norm) != 2) throw std::runtime_error("cnn: the iterative strategy takes no box inputs");
    Matrix window = past;
    for (uint32_t s = 0; s < horizon; ++s) {
      const Matrix step =
          DenormalizeOutputs(norm, window, nets.at(0)->Forward(NormalizeInputs(norm, window)), residual, 0);
      out.middleCols(2 * static_cast<Index>(s), 2) = step.leftCols(2);
      if (alpha > 1) {
        Matrix shifted(window.rows(), window.cols());
        shifted.leftCols(window.cols() - 2) = window.rightCols(window.cols() - 2);
        shifted.rightCols(2) = step.leftCols(2);
        window.swap(shifted);
      } else {
        window = step.leftCols(2);
      }
    }
    return out;
  }
  const Matrix in = NormalizeInputs(norm, past, box);
  for (size_t i = 0; i < nets.size(); ++i) {
    const Matrix p = DenormalizeOutputs(norm, past, nets[i]->Forward(in), residual, first_step[i]);
    out.middleCols(2 * static_cast<Index>(first_step[i]), p.cols()) = p;
  }
  return out;
}

Matrix CnnForecaster::Predict(const Matrix& past, const Matrix& box) const {
  std::vector<const nn::Cnn*> p;
  for (const auto& n : nets) p.push_back(&n);
  return PredictWith(strategy, alpha, horizon(), normalization, residual, p, first_step, past, box);
}

formats::ModelSpec CnnForecaster::ToModelSpec() const {
  formats::ModelSpec spec;
  spec.alpha = alpha;
  spec.beta = beta;
  spec.strategy = strategy;
  for (size_t i = 0; i < nets.size(); ++i) spec.networks.push_back(nets[i].ToNetworkSpec(first_step[i]));
  spec.normalization = normalization;
  if (box_inputs()) spec.input_features = formats::BoxInputFeatures();
  // The runtime adds the same constant-velocity base (schema Normalization.residual_base).
  if (residual.constant_velocity) {
    spec.normalization.residual_base = formats::ResidualBase::kConstantVelocity;
    spec.normalization.velocity_span = residual.velocity_span;
  }
  return spec;
}

}  // namespace trajcast::train
