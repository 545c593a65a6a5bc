#include "toolchain/train/dataset.h"

#include <array>
#include <cmath>
#include <stdexcept>

namespace trajcast::train {

Matrix Steps(const std::vector<Window>& windows, const std::vector<size_t>& index, uint32_t first,
             uint32_t steps) {
  Matrix m(static_cast<Eigen::Index>(index.size()), 2 * static_cast<Eigen::Index>(steps));
  for (size_t r = 0; r < index.size(); ++r) {
    const Window& w = windows.at(index[r]);
    if (w.xy.size() < 2 * static_cast<size_t>(first + steps)) throw std::runtime_error("window too short");
    for (uint32_t k = 0; k < 2 * steps; ++k) m(static_cast<Eigen::Index>(r), k) = w.xy[2 * first + k];
  }
  return m;
}

Matrix BoxSteps(const std::vector<Window>& windows, const std::vector<size_t>& index, uint32_t first,
                uint32_t steps) {
  Matrix m(static_cast<Eigen::Index>(index.size()), 2 * static_cast<Eigen::Index>(steps));
  for (size_t r = 0; r < index.size(); ++r) {
    const Window& w = windows.at(index[r]);
    if (w.wh.empty()) {  // a window made without box sizes: none known
      m.row(static_cast<Eigen::Index>(r)).setZero();
      continue;
    }
    if (w.wh.size() < 2 * static_cast<size_t>(first + steps)) throw std::runtime_error("window too short");
    for (uint32_t k = 0; k < 2 * steps; ++k) m(static_cast<Eigen::Index>(r), k) = w.wh[2 * first + k];
  }
  return m;
}

uint32_t InputChannels(const formats::NormalizationSpec& n) {
  if ((n.input_mean.size() != 2 && n.input_mean.size() != 4) || n.input_std.size() != n.input_mean.size()) {
    throw std::runtime_error("normalisation: input_mean and input_std must both hold 2 or 4 entries");
  }
  return static_cast<uint32_t>(n.input_mean.size());
}

namespace {

void Ref(const formats::NormalizationSpec& n, const Matrix& past, Eigen::Index row, float* rx, float* ry) {
  if (n.relative_to_last) {
    *rx = past(row, past.cols() - 2);
    *ry = past(row, past.cols() - 1);
  } else {
    *rx = 0;
    *ry = 0;
  }
}

void Stats(const Matrix& m, const Matrix& past, bool relative, std::array<float, 2>* mean,
           std::array<float, 2>* stddev) {
  for (int c = 0; c < 2; ++c) {
    double s = 0, ss = 0;
    size_t n = 0;
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      const double ref = relative ? past(r, past.cols() - 2 + c) : 0.0;
      for (Eigen::Index k = c; k < m.cols(); k += 2) {
        const double v = m(r, k) - ref;
        s += v;
        ss += v * v;
        ++n;
      }
    }
    const double mu = n ? s / static_cast<double>(n) : 0.0;
    const double var = n ? std::max(0.0, ss / static_cast<double>(n) - mu * mu) : 1.0;
    const double sd = std::sqrt(var);
    (*mean)[c] = static_cast<float>(mu);
    (*stddev)[c] = sd < 1e-6 ? 1.0f : static_cast<float>(sd);
  }
}

}  // namespace

Matrix ResidualBaseForecast(const ResidualBase& base, const Matrix& past, uint32_t first_step, uint32_t steps) {
  Matrix out = Matrix::Zero(past.rows(), 2 * static_cast<Eigen::Index>(steps));
  if (!base.constant_velocity) return out;
  const Eigen::Index a = past.cols() / 2, span = base.velocity_span;
  if (span < 1 || span >= a) throw std::runtime_error("residual base: velocity span must be in [1, alpha)");
  for (Eigen::Index r = 0; r < past.rows(); ++r) {
    for (int c = 0; c < 2; ++c) {
      const float p = past(r, 2 * (a - 1) + c);
      const float v = (p - past(r, 2 * (a - 1 - span) + c)) / static_cast<float>(span);
      for (Eigen::Index s = 0; s < steps; ++s) {
        out(r, 2 * s + c) = p + static_cast<float>(first_step + s + 1) * v;
      }
    }
  }
  return out;
}

formats::NormalizationSpec FitNormalization(bool relative, const Matrix& past, const Matrix& future,
                                            const ResidualBase& base, bool isotropic_output, const Matrix& past_box) {
  formats::NormalizationSpec n;
  const bool box = past_box.size() > 0;
  if (box && (past_box.rows() != past.rows() || past_box.cols() != past.cols())) {
    throw std::runtime_error("normalisation: box sizes do not match the positions' shape");
  }
  if (!relative) {
    if (base.constant_velocity) throw std::runtime_error("a residual base needs relative normalisation");
    if (box) n.input_mean = {0, 0, 0, 0}, n.input_std = {1, 1, 1, 1};
    return n;
  }
  n.relative_to_last = true;
  std::array<float, 2> mean{}, stddev{};
  Stats(past, past, true, &mean, &stddev);
  n.input_mean = {mean[0], mean[1]};
  n.input_std = {stddev[0], stddev[1]};
  if (box) {
    Stats(past_box, past_box, false, &mean, &stddev);
    n.input_mean.insert(n.input_mean.end(), mean.begin(), mean.end());
    n.input_std.insert(n.input_std.end(), stddev.begin(), stddev.end());
  }
  if (base.constant_velocity) {
    // future - base + last = the residual, with the stats' own "- last".
    Matrix resid = future - ResidualBaseForecast(base, past, 0, static_cast<uint32_t>(future.cols() / 2));
    for (Eigen::Index k = 0; k < resid.cols(); ++k) resid.col(k) += past.col(past.cols() - 2 + (k & 1));
    Stats(resid, past, true, &n.output_mean, &n.output_std);
  } else {
    Stats(future, past, true, &n.output_mean, &n.output_std);
  }
  if (isotropic_output) {
    const float sd = std::sqrt(0.5f * (n.output_std[0] * n.output_std[0] + n.output_std[1] * n.output_std[1]));
    n.output_std = {sd, sd};
  }
  return n;
}

Matrix NormalizeInputs(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& box) {
  const uint32_t channels = InputChannels(n);
  if (channels == 4 && (box.rows() != past.rows() || box.cols() != past.cols())) {
    throw std::runtime_error("this model takes box sizes as inputs: the windows' (w, h) are missing");
  }
  const Eigen::Index steps = past.cols() / 2;
  Matrix out(past.rows(), channels * steps);
  for (Eigen::Index r = 0; r < past.rows(); ++r) {
    float ref[2];
    Ref(n, past, r, &ref[0], &ref[1]);
    for (Eigen::Index t = 0; t < steps; ++t) {
      for (int c = 0; c < 2; ++c) {
        out(r, channels * t + c) = (past(r, 2 * t + c) - ref[c] - n.input_mean[c]) / n.input_std[c];
      }
      for (uint32_t c = 2; c < channels; ++c) {
        out(r, channels * t + c) = (box(r, 2 * t + c - 2) - n.input_mean[c]) / n.input_std[c];
      }
    }
  }
  return out;
}

Matrix NormalizeTargets(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& future,
                        const ResidualBase& base, uint32_t first_step) {
  if (base.constant_velocity) {
    // The residual r = future - base; normalised as (r - mean) / std (the base already holds ref).
    const Matrix r = future - ResidualBaseForecast(base, past, first_step, static_cast<uint32_t>(future.cols() / 2));
    Matrix out(r.rows(), r.cols());
    for (Eigen::Index k = 0; k < r.cols(); ++k) {
      const int c = static_cast<int>(k & 1);
      out.col(k) = (r.col(k).array() - n.output_mean[c]) / n.output_std[c];
    }
    return out;
  }
  Matrix out(future.rows(), future.cols());
  for (Eigen::Index r = 0; r < future.rows(); ++r) {
    float ref[2];
    Ref(n, past, r, &ref[0], &ref[1]);
    for (Eigen::Index k = 0; k < future.cols(); ++k) {
      const int c = static_cast<int>(k & 1);
      out(r, k) = (future(r, k) - ref[c] - n.output_mean[c]) / n.output_std[c];
    }
  }
  return out;
}

Matrix DenormalizeOutputs(const formats::NormalizationSpec& n, const Matrix& past, const Matrix& out,
                          const ResidualBase& base, uint32_t first_step) {
  if (base.constant_velocity) {
    Matrix p = ResidualBaseForecast(base, past, first_step, static_cast<uint32_t>(out.cols() / 2));
    for (Eigen::Index k = 0; k < out.cols(); ++k) {
      const int c = static_cast<int>(k & 1);
      p.col(k).array() += out.col(k).array() * n.output_std[c] + n.output_mean[c];
    }
    return p;
  }
  Matrix p(out.rows(), out.cols());
  for (Eigen::Index r = 0; r < out.rows(); ++r) {
    float ref[2];
    Ref(n, past, r, &ref[0], &ref[1]);
    for (Eigen::Index k = 0; k < out.cols(); ++k) {
      const int c = static_cast<int>(k & 1);
      p(r, k) = out(r, k) * n.output_std[c] + n.output_mean[c] + ref[c];
    }
  }
  return p;
}

}  // namespace trajcast::train
