// Windows as matrices, and the normalisation the model file can express (schemas Normalization):
//   in  = (p[t][c] - ref[c] - input_mean[c]) / input_std[c]
//   p'  = out[s][c] * output_std[c] + output_mean[c] + ref[c]
// ref = the last past position when relative_to_last, else (0, 0). Channels c: 0 = x, 1 = y.
// With a constant-velocity residual base (the schema's Normalization.residual_base =
// ConstantVelocity and velocity_span, carried here beside the spec until formats has them):
//   p'[s][c] = out[s][c] * output_std[c] + output_mean[c] + p[alpha-1][c] + (s+1) * v[c],
//   v[c] = (p[alpha-1][c] - p[alpha-1-span][c]) / span,
// s the 0-based horizon step (first_step + the network's own step); the iterative strategy takes
// it with s = 0 at every rolled-out step, on the rolled window.
//
// Shapes (row-major, one row per window): past [n][2*alpha] = (x0,y0,x1,y1,...) pixels,
// future [n][2*steps] pixels, normalised tensors of the same shapes.
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_DATASET_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_DATASET_H_

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "formats/model_file.h"
#include "toolchain/train/windows.h"

namespace trajcast::train {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  // == nn::Matrix
using MatrixD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct ResidualBase {
  bool constant_velocity = false;
  uint32_t velocity_span = 1;  // 1 <= span < alpha
};

// Steps [first, first + steps) of the selected windows.
Matrix Steps(const std::vector<Window>& windows, const std::vector<size_t>& index, uint32_t first,
             uint32_t steps);

// Mean and std (population) per channel of past - ref and future - ref over all rows and steps;
// a std below 1e-6 becomes 1. relative == false gives the identity (mean 0, std 1, ref 0): the
// paper's raw pixels. Outputs are the targets minus the residual base when it is set.
// isotropic_output: one output std for x and y (the root of the mean of both variances), so the
// loss in normalised units is the pixel MSE over one constant and weighs x and y errors alike.
formats::NormalizationSpec FitNormalization(bool relative, const Matrix& past, const Matrix& future,
                                            const ResidualBase& base = {}, bool isotropic_output = false);

Matrix NormalizeInputs(const formats::NormalizationSpec& n, const Matrix& past);
Matrix NormalizeTargets(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& future,
                        const ResidualBase& base = {}, uint32_t first_step = 0);
Matrix DenormalizeOutputs(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& out,
                          const ResidualBase& base = {}, uint32_t first_step = 0);
// The base alone: [n][2*steps] pixels of p[alpha-1] + (first_step+s+1) v, or zeros when unset.
Matrix ResidualBaseForecast(const ResidualBase& base, const Matrix& past, uint32_t first_step, uint32_t steps);

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_DATASET_H_
