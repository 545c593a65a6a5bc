#include "toolchain/nn/layers.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace trajcast::nn::detail {

// col[b*T + t][k*C + c] = a[b*T + t + k - pad][c], zero outside the sequence.
void Im2Col(const float* a, Index batch, Index steps, Index channels, Index kernel, float* col,
            int threads) {
  const Index pad = (kernel - 1) / 2;
  const Index width = kernel * channels;
  const size_t bytes = static_cast<size_t>(channels) * sizeof(float);
  const int t = batch * steps * width > (1 << 18) ? threads : 1;
  ParallelRange(batch * steps, 8, t, [&](Index begin, Index end) {
    for (Index r = begin; r < end; ++r) {
      const Index b = r / steps, s = r % steps;
      float* row = col + r * width;
      for (Index k = 0; k < kernel; ++k) {
        const Index src = s + k - pad;
        if (src < 0 || src >= steps) {
          std::memset(row + k * channels, 0, bytes);
        } else {
          std::memcpy(row + k * channels, a + (b * steps + src) * channels, bytes);
        }
      }
    }
  });
}

// The adjoint of Im2Col: da[b*T + s][c] = sum over (t, k) with t + k - pad = s of dcol[..].
void Col2Im(const float* dcol, Index batch, Index steps, Index channels, Index kernel, float* da,
            int threads) {
  const Index pad = (kernel - 1) / 2;
  const Index width = kernel * channels;
  const int t = batch * steps * width > (1 << 18) ? threads : 1;
  ParallelRange(batch * steps, 8, t, [&](Index begin, Index end) {
    for (Index r = begin; r < end; ++r) {
      const Index b = r / steps, s = r % steps;
      float* out = da + r * channels;
      std::memset(out, 0, static_cast<size_t>(channels) * sizeof(float));
      for (Index k = 0; k < kernel; ++k) {
        const Index src = s - k + pad;
        if (src < 0 || src >= steps) continue;
        const float* in = dcol + (b * steps + src) * width + k * channels;
        for (Index c = 0; c < channels; ++c) out[c] += in[c];
      }
    }
  });
}

// Keeps the first maximum over time per channel, as the runtime does.
void MaxPool(const float* a, Index batch, Index steps, Index channels, float* pooled,
             int32_t* argmax) {
  for (Index b = 0; b < batch; ++b) {
    float* best = pooled + b * channels;
    int32_t* idx = argmax + b * channels;
    const float* first = a + b * steps * channels;
    std::memcpy(best, first, static_cast<size_t>(channels) * sizeof(float));
    std::fill(idx, idx + channels, 0);
    for (Index t = 1; t < steps; ++t) {
      const float* row = first + t * channels;
      for (Index c = 0; c < channels; ++c) {
        if (row[c] > best[c]) {
          best[c] = row[c];
          idx[c] = static_cast<int32_t>(t);
        }
      }
    }
  }
}

void ApplyRelu(Matrix& m) { m = m.cwiseMax(0.0f); }

// d *= (activation > 0): the ReLU gradient, taken from the layer's output.
void MaskRelu(Matrix& d, const Matrix& activation) {
  d.array() *= (activation.array() > 0.0f).cast<float>();
}

double EvalLoss(const Matrix& y, const Matrix& t, const LossSpec& spec, Matrix* grad) {
  if (spec.kind == LossKind::kMse) {
    if (grad == nullptr) return (y - t).cast<double>().squaredNorm() / static_cast<double>(y.size());
    *grad = y - t;
    const double loss = grad->cast<double>().squaredNorm() / static_cast<double>(y.size());
    *grad *= 2.0f / static_cast<float>(y.size());
    return loss;
  }
  if (spec.kind != LossKind::kAde) throw std::runtime_error("cnn: unknown loss kind");
  if (!(spec.scale_x > 0) || !(spec.scale_y > 0) || !std::isfinite(spec.scale_x) || !std::isfinite(spec.scale_y)) {
    throw std::runtime_error("cnn: ADE loss scales must be finite and > 0");
  }
  const double sx2 = static_cast<double>(spec.scale_x) * spec.scale_x;
  const double sy2 = static_cast<double>(spec.scale_y) * spec.scale_y;
  const Index steps = y.cols() / 2;
  const double n = static_cast<double>(y.rows()) * static_cast<double>(steps);
  if (grad != nullptr) grad->resize(y.rows(), y.cols());
  double sum = 0;
  for (Index r = 0; r < y.rows(); ++r) {
    for (Index s = 0; s < steps; ++s) {
      const double ex = static_cast<double>(y(r, 2 * s)) - t(r, 2 * s);
      const double ey = static_cast<double>(y(r, 2 * s + 1)) - t(r, 2 * s + 1);
      const double root = std::sqrt(sx2 * ex * ex + sy2 * ey * ey + kAdeEps);
      sum += root;
      if (grad != nullptr) {
        (*grad)(r, 2 * s) = static_cast<float>(sx2 * ex / (root * n));
        (*grad)(r, 2 * s + 1) = static_cast<float>(sy2 * ey / (root * n));
      }
    }
  }
  return sum / n;
}

}  // namespace trajcast::nn::detail
