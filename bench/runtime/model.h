// The network every peer runs in bench/runtime: the paper's 1-D CNN (7 conv layers, global max
// pool over time, dense layers, a joint head), its random weights and a float64 reference.
//
// Layouts (the same as the model file, formats/model_file.h):
//   input   [vehicle][alpha][2]          time-major, (x, y) per step
//   conv    weights [Cout][K][Cin], bias [Cout]; zero 'same' padding, pad_left = (K - 1) / 2
//   dense   weights [out][in], bias [out]
//   output  [vehicle][2 * horizon]       the head's outputs; index 2 * step + coordinate
#ifndef TRAJCAST_BENCH_RUNTIME_MODEL_H_
#define TRAJCAST_BENCH_RUNTIME_MODEL_H_

#include <cstdint>
#include <string>
#include <vector>

namespace trajcast::bench {

enum class Act { kLinear, kRelu };

struct ConvLayer {
  uint32_t in = 0, out = 0, kernel = 0;
  std::vector<float> weights;  // [out][kernel][in]
  std::vector<float> bias;     // [out]
};

struct DenseLayer {
  uint32_t in = 0, out = 0;
  bool activation = true;      // false for the head (always linear)
  std::vector<float> weights;  // [out][in]
  std::vector<float> bias;     // [out]
};

struct Model {
  // "paper" (PaperModel), "default" (the network `trajcast train` writes by default) or "flatten"
  // (that network with Flatten instead of the pool, schema 1.6): rows of other families than
  // "paper" are not read by the targets.
  std::string family = "paper";
  bool flatten = false;   // Flatten instead of the global max pool: the first dense takes alpha x C
  uint32_t alpha = 25;    // input steps
  uint32_t horizon = 25;  // head: 2 * horizon outputs
  uint32_t kernel = 3;
  Act act = Act::kLinear;
  std::vector<ConvLayer> convs;
  std::vector<DenseLayer> dense;  // hidden layers, then the head

  uint32_t outputs() const { return 2 * horizon; }
  std::string name() const;  // e.g. "k3 linear"
  // Multiply-adds of one forecast of the unfolded network with dense convolutions (the padding
  // taps counted, as oneDNN and the others compute them): 52,745,104 for the paper's k3 model.
  uint64_t MultiplyAdds() const;
};

// The paper's model (filters 24..1024, dense 256/128/64, head 2 x 25), weights from a fixed seed:
// normal with std sqrt(gain / fan_in), gain 2 for ReLU and 1 for linear, so that activations
// stay O(1) through the eleven layers; biases normal with std 0.05.
Model PaperModel(uint32_t kernel, Act act, uint64_t seed);

// The network `trajcast train` writes by default (conv 32-64-64, dense 64, head 2 x 25; weights as
// PaperModel's), with the global max pool (family "default") or, flatten, a Flatten (schema 1.6,
// family "flatten": the first dense takes 25 x 64 features).
Model DefaultModel(uint32_t kernel, Act act, uint64_t seed, bool flatten);

// Inputs for `vehicles` vehicles, [vehicle][alpha][2], standard normal, fixed seed.
std::vector<float> RandomInputs(const Model& m, uint32_t vehicles, uint64_t seed);

// The float64 reference forward pass, [vehicle][outputs].
std::vector<double> ReferenceForward(const Model& m, const std::vector<float>& inputs,
                                     uint32_t vehicles);

}  // namespace trajcast::bench

#endif  // TRAJCAST_BENCH_RUNTIME_MODEL_H_
