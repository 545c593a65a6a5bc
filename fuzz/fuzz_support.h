// Shared by the fuzz targets: invariant checks that abort (libFuzzer and the regression replay
// both report an abort as a failure), buffers sized exactly so ASan sees one byte past the end,
// a byte reader for decoding fuzzer input, and the small valid models the seeds start from.
#ifndef TRAJCAST_FUZZ_FUZZ_SUPPORT_H_
#define TRAJCAST_FUZZ_FUZZ_SUPPORT_H_

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "formats/model_file.h"
#include "tests/support/model_fixtures.h"
#include "toolchain/export/fold.h"
#include "trajcast/forecaster.h"
#include "trajcast/status.h"

#define FUZZ_CHECK(cond)                                                            \
  do {                                                                              \
    if (!(cond)) {                                                                  \
      std::fprintf(stderr, "%s:%d: fuzz invariant failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                 \
    }                                                                               \
  } while (0)

namespace trajcast::fuzz {

// Heap bytes with the requested alignment and exactly `size` usable bytes (posix_memalign takes
// any size, so ASan's redzone starts right after the last byte).
class ExactBuffer {
 public:
  ExactBuffer(size_t size, size_t alignment) : size_(size) {
    void* p = nullptr;
    if (alignment < sizeof(void*)) alignment = sizeof(void*);  // posix_memalign's minimum
    FUZZ_CHECK(posix_memalign(&p, alignment, size == 0 ? 1 : size) == 0);
    data_.reset(static_cast<uint8_t*>(p));
  }
  ExactBuffer(const uint8_t* bytes, size_t size, size_t alignment) : ExactBuffer(size, alignment) {
    if (size != 0) std::memcpy(data_.get(), bytes, size);
  }
  uint8_t* data() { return data_.get(); }
  const uint8_t* data() const { return data_.get(); }
  size_t size() const { return size_; }

 private:
  struct Free {
    void operator()(uint8_t* p) const { std::free(p); }
  };
  std::unique_ptr<uint8_t, Free> data_;
  size_t size_;
};

inline bool IsValidStatus(Status s) {
  const auto v = static_cast<int32_t>(s);
  return v >= static_cast<int32_t>(Status::kOk) && v <= static_cast<int32_t>(Status::kBoxRequired);  // the last value
}

// Reads fuzzer input front to back; past the end every read yields zero.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : p_(data), end_(data + size) {}
  bool empty() const { return p_ == end_; }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }
  uint8_t U8() { return p_ < end_ ? *p_++ : 0; }
  uint32_t U32() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(U8()) << (8 * i);
    return v;
  }
  float F32Bits() {
    const uint32_t bits = U32();
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
  }
  // A position: mostly plausible pixels, sometimes raw bits (NaN, inf, huge, denormal).
  float Coordinate() {
    const uint8_t mode = U8();
    if (mode < 200) return static_cast<float>(static_cast<int16_t>(U8() | U8() << 8)) / 16.0f;
    return F32Bits();
  }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
};

// Schema 1.6: Conv1D -> Flatten -> Dense (ReLU, iterative), an MLP on the window (joint), and an
// ensemble of three independent members (appended last: earlier seeds keep their index).
inline void AddSchema16Seeds(std::vector<formats::ModelSpec>* out) {
  using testing::SmallModel;
  using testing::SmallModelOptions;
  std::vector<formats::ModelSpec>& specs = *out;
  for (bool mlp : {false, true}) {
    SmallModelOptions f;
    f.strategy = mlp ? Strategy::kJoint : Strategy::kIterative;
    f.alpha = 4;
    f.beta = 7;
    f.filters = mlp ? std::vector<uint32_t>{} : std::vector<uint32_t>{3};
    f.dense = {4};
    f.pool = formats::LayerKind::kFlatten;
    f.seed = mlp ? 41u : 42u;
    specs.push_back(SmallModel(f));
  }
  formats::ModelSpec ensemble = specs[2];  // the independent ReLU model, then two more seeds
  for (uint32_t seed : {43u, 44u}) {
    SmallModelOptions e;
    e.strategy = Strategy::kIndependent;
    e.alpha = 4;
    e.beta = 7;
    e.filters = {3};
    e.dense = {4};
    e.seed = seed;
    const formats::ModelSpec member = SmallModel(e);
    ensemble.networks.insert(ensemble.networks.end(), member.networks.begin(), member.networks.end());
  }
  ensemble.ensemble_size = 3;
  specs.push_back(ensemble);
}

// The valid models every model target starts from: each strategy, ReLU and linear, conv stacks
// with kernels smaller and larger than the window, and a conv-free pool -> dense net.
inline std::vector<formats::ModelSpec> SeedModelSpecs() {
  using testing::SmallModel;
  using testing::SmallModelOptions;
  std::vector<formats::ModelSpec> specs;
  for (Strategy st : {Strategy::kJoint, Strategy::kIndependent, Strategy::kIterative}) {
    for (formats::Activation act : {formats::Activation::kRelu, formats::Activation::kLinear}) {
      SmallModelOptions o;
      o.strategy = st;
      o.activation = act;
      o.alpha = 4;
      o.beta = 7;
      o.filters = {3};
      o.dense = {4};
      o.relative = act == formats::Activation::kRelu;
      o.seed = static_cast<uint32_t>(specs.size() + 1);
      specs.push_back(SmallModel(o));
    }
  }
  SmallModelOptions wide;  // kernel wider than the window, two conv layers, no hidden dense
  wide.alpha = 2;
  wide.beta = 3;
  wide.kernel = 5;
  wide.filters = {2, 3};
  wide.dense = {};
  specs.push_back(SmallModel(wide));
  SmallModelOptions one;  // alpha = 1, no conv at all: pool over one step, then dense
  one.alpha = 1;
  one.beta = 3;
  one.filters = {};
  one.dense = {3};
  one.strategy = Strategy::kIndependent;
  one.block = 1;
  specs.push_back(SmallModel(one));
  // Box inputs (input_features [X, Y, BoxWidth, BoxHeight]): a ReLU joint model and
  // a linear independent one (folded below).
  for (Strategy st : {Strategy::kJoint, Strategy::kIndependent}) {
    SmallModelOptions box;
    box.strategy = st;
    box.alpha = 4;
    box.beta = 7;
    box.filters = {3};
    box.dense = {4};
    box.box_inputs = true;
    box.activation = st == Strategy::kJoint ? formats::Activation::kRelu : formats::Activation::kLinear;
    specs.push_back(SmallModel(box));
  }
  // The folded form (FoldedConvPool) of every linear model, with fp32, fp16 and int8 kernels.
  const size_t layer_form = specs.size();
  for (size_t i = 0; i < layer_form; ++i) {
    if (!exporter::CanFold(specs[i])) continue;
    for (formats::WeightType w : {formats::WeightType::kFloat32, formats::WeightType::kFloat16, formats::WeightType::kInt8}) {
      exporter::FoldOptions fold;
      fold.weights = w;
      specs.push_back(exporter::FoldModel(specs[i], fold));
    }
  }
  AddSchema16Seeds(&specs);
  return specs;
}

}  // namespace trajcast::fuzz

#endif  // TRAJCAST_FUZZ_FUZZ_SUPPORT_H_
