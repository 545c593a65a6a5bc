// Windows as matrices, and the normalisation the model file can express (schemas Normalization):
//   in  = (p[t][c] - ref[c] - input_mean[c]) / input_std[c]
//   p'  = out[s][c] * output_std[c] + output_mean[c] + ref[c]
// ref = the last past position when relative_to_last, else (0, 0). Channels c: 0 = x, 1 = y.
// With box inputs (input_mean and input_std of 4 entries; the model file's input_features
// [X, Y, BoxWidth, BoxHeight]) the network also sees, per past step,
//   in_w = (w[t] - input_mean[2]) / input_std[2],  in_h = (h[t] - input_mean[3]) / input_std[3]
// (box sizes in pixels, never relative), interleaved per step as (x, y, w, h); outputs stay (x, y).
// With a constant-velocity residual base (the schema's Normalization.residual_base =
// ConstantVelocity and velocity_span, carried here beside the spec until formats has them):
//   p'[s][c] = out[s][c] * output_std[c] + output_mean[c] + p[alpha-1][c] + (s+1) * v[c],
//   v[c] = (p[alpha-1][c] - p[alpha-1-span][c]) / span,
// s the 0-based horizon step (first_step + the network's own step); the iterative strategy takes
// it with s = 0 at every rolled-out step, on the rolled window.
//
// Shapes (row-major, one row per window): past [n][2*alpha] = (x0,y0,x1,y1,...) pixels,
// box [n][2*alpha] = (w0,h0,w1,h1,...) pixels, future [n][2*steps] pixels; normalised inputs
// [n][C*alpha] (C = 2 or 4 input channels), normalised targets as future.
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

// Steps [first, first + steps) of the selected windows: positions, and (BoxSteps) box sizes
// (zeros for a window whose wh is empty).
Matrix Steps(const std::vector<Window>& windows, const std::vector<size_t>& index, uint32_t first,
             uint32_t steps);
Matrix BoxSteps(const std::vector<Window>& windows, const std::vector<size_t>& index, uint32_t first,
                uint32_t steps);

// Mean and std (population) per channel of past - ref and future - ref over all rows and steps;
// a std below 1e-6 becomes 1. relative == false gives the identity (mean 0, std 1, ref 0): the
// paper's raw pixels. Outputs are the targets minus the residual base when it is set.
// isotropic_output: one output std for x and y (the root of the mean of both variances), so the
// loss in normalised units is the pixel MSE over one constant and weighs x and y errors alike.
// past_box non-empty: box inputs, their mean and std (population, over all rows and steps; the
// identity when relative == false) appended to input_mean and input_std.
formats::NormalizationSpec FitNormalization(bool relative, const Matrix& past, const Matrix& future,
                                            const ResidualBase& base = {}, bool isotropic_output = false,
                                            const Matrix& past_box = Matrix());

// Input channels of a normalisation: input_mean.size(), 2 or 4.
uint32_t InputChannels(const formats::NormalizationSpec& n);
// past [n][2*alpha], box [n][2*alpha] (required with 4 input channels, ignored with 2) ->
// [n][C*alpha]. Throws on a missing or mis-shaped box.
Matrix NormalizeInputs(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& box = Matrix());
Matrix NormalizeTargets(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& future,
                        const ResidualBase& base = {}, uint32_t first_step = 0);
Matrix DenormalizeOutputs(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& out,
                          const ResidualBase& base = {}, uint32_t first_step = 0);
// The base alone: [n][2*steps] pixels of p[alpha-1] + (first_step+s+1) v, or zeros when unset.
Matrix ResidualBaseForecast(const ResidualBase& base, const Matrix& past, uint32_t first_step, uint32_t steps);

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_DATASET_H_
