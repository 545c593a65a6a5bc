#include "bench/runtime/model.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace trajcast::bench {

std::string Model::name() const {
  return (family == "paper" ? std::string() : family + " ") + "k" + std::to_string(kernel) +
         (act == Act::kRelu ? " relu" : " linear");
}

uint64_t Model::MultiplyAdds() const {
  uint64_t n = 0;
  for (const ConvLayer& c : convs) n += uint64_t{alpha} * c.kernel * c.in * c.out;
  for (const DenseLayer& d : dense) n += uint64_t{d.in} * d.out;
  return n;
}

namespace {

Model BuildModel(const std::vector<uint32_t>& filters, std::vector<uint32_t> sizes, uint32_t kernel, Act act,
                 uint64_t seed, bool flatten) {
  Model m;
  m.kernel = kernel;
  m.act = act;
  m.flatten = flatten;
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  const double gain = act == Act::kRelu ? 2.0 : 1.0;
  uint32_t channels = 2;
  for (uint32_t f : filters) {
    ConvLayer c;
    c.in = channels;
    c.out = f;
    c.kernel = kernel;
    const float s = static_cast<float>(std::sqrt(gain / (static_cast<double>(channels) * kernel)));
    c.weights.resize(size_t{f} * kernel * channels);
    for (float& w : c.weights) w = s * normal(rng);
    c.bias.resize(f);
    for (float& b : c.bias) b = 0.05f * normal(rng);
    channels = f;
    m.convs.push_back(std::move(c));
  }
  sizes.push_back(m.outputs());
  if (flatten) channels *= m.alpha;
  for (size_t i = 0; i < sizes.size(); ++i) {
    DenseLayer d;
    d.in = channels;
    d.out = sizes[i];
    d.activation = i + 1 < sizes.size();
    const float s = static_cast<float>(std::sqrt((d.activation ? gain : 1.0) / channels));
    d.weights.resize(size_t{d.out} * d.in);
    for (float& w : d.weights) w = s * normal(rng);
    d.bias.resize(d.out);
    for (float& b : d.bias) b = 0.05f * normal(rng);
    channels = d.out;
    m.dense.push_back(std::move(d));
  }
  return m;
}

}  // namespace

Model PaperModel(uint32_t kernel, Act act, uint64_t seed) {
  return BuildModel({24, 32, 64, 128, 256, 512, 1024}, {256, 128, 64}, kernel, act, seed, false);
}

Model DefaultModel(uint32_t kernel, Act act, uint64_t seed, bool flatten) {
  Model m = BuildModel({32, 64, 64}, {64}, kernel, act, seed, flatten);
  m.family = flatten ? "flatten" : "default";
  return m;
}

std::vector<float> RandomInputs(const Model& m, uint32_t vehicles, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<float> x(size_t{vehicles} * m.alpha * 2);
  for (float& v : x) v = normal(rng);
  return x;
}

std::vector<double> ReferenceForward(const Model& m, const std::vector<float>& inputs,
                                     uint32_t vehicles) {
  const bool relu = m.act == Act::kRelu;
  const int T = static_cast<int>(m.alpha);
  std::vector<double> out(size_t{vehicles} * m.outputs());
  for (uint32_t v = 0; v < vehicles; ++v) {
    std::vector<double> a(inputs.begin() + size_t{v} * T * 2, inputs.begin() + size_t{v + 1} * T * 2);
    uint32_t cin = 2;
    for (const ConvLayer& c : m.convs) {  // a: [T][cin] -> b: [T][cout]
      std::vector<double> b(static_cast<size_t>(T) * c.out);
      const int pad = static_cast<int>(c.kernel - 1) / 2;
      for (int t = 0; t < T; ++t) {
        for (uint32_t o = 0; o < c.out; ++o) {
          double s = c.bias[o];
          for (uint32_t k = 0; k < c.kernel; ++k) {
            const int ti = t + static_cast<int>(k) - pad;
            if (ti < 0 || ti >= T) continue;
            const float* w = &c.weights[(size_t{o} * c.kernel + k) * cin];
            const double* x = &a[size_t(ti) * cin];
            for (uint32_t i = 0; i < cin; ++i) s += double{w[i]} * x[i];
          }
          b[size_t(t) * c.out + o] = relu ? std::max(s, 0.0) : s;
        }
      }
      a.swap(b);
      cin = c.out;
    }
    std::vector<double> h(cin, -INFINITY);  // global max pool over time
    for (int t = 0; t < T; ++t)
      for (uint32_t ch = 0; ch < cin; ++ch) h[ch] = std::max(h[ch], a[size_t(t) * cin + ch]);
    if (m.flatten) h = a;  // Flatten: [T][C] as T * C features
    for (const DenseLayer& d : m.dense) {
      std::vector<double> g(d.out);
      for (uint32_t o = 0; o < d.out; ++o) {
        double s = d.bias[o];
        for (uint32_t i = 0; i < d.in; ++i) s += double{d.weights[size_t{o} * d.in + i]} * h[i];
        g[o] = (relu && d.activation) ? std::max(s, 0.0) : s;
      }
      h.swap(g);
    }
    std::copy(h.begin(), h.end(), out.begin() + size_t{v} * m.outputs());
  }
  return out;
}

}  // namespace trajcast::bench
