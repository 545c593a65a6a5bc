// Windows as matrices, and the normalisation the model file can express (schemas Normalization):
//   in  = (p[t][c] - ref[c] - input_mean[c]) / input_std[c]
//   p'  = out[s][c] * output_std[c] + output_mean[c] + ref[c]
// ref = the last past position when relative_to_last, else (0, 0). Channels c: 0 = x, 1 = y.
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

// Steps [first, first + steps) of the selected windows.
Matrix Steps(const std::vector<Window>& windows, const std::vector<size_t>& index, uint32_t first,
             uint32_t steps);

// Mean and std (population) per channel of past - ref and future - ref over all rows and steps;
// a std below 1e-6 becomes 1. relative == false gives the identity (mean 0, std 1, ref 0): the
// paper's raw pixels.
formats::NormalizationSpec FitNormalization(bool relative, const Matrix& past, const Matrix& future);

Matrix NormalizeInputs(const formats::NormalizationSpec& n, const Matrix& past);
Matrix NormalizeTargets(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& future);
Matrix DenormalizeOutputs(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& out);

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_DATASET_H_
