// ReadOnnx: each graph output traced back to the input as a chain of nodes (one computed input
// each), then read forward into one network's layers. The activation's form is tracked:
//   kSeq [N, C, T] -> (pool) kPooled [N, C, 1] -> kFeat [N, F]; a Flatten of kSeq is C-major in
// ONNX ([c][t]) and time-major in the runtime ([t][c]), so the next Dense's columns are permuted.
#include <algorithm>
#include <set>

#include "host/sha256.h"
#include "toolchain/onnx/meta.h"
#include "toolchain/onnx/onnx.h"
#include "toolchain/onnx/proto.h"

namespace trajcast::onnx_io {
namespace {

using detail::Const;
using detail::Fail;
using formats::LayerKind;
using formats::LayerSpec;

struct Value {
  enum Kind { kSeq, kPooled, kFeat } kind = kSeq;
  uint32_t c = 0, t = 0, f = 0;
  bool flat_ct = false;    // kFeat from a Flatten of [N, C, T]: index c * T + t
  bool layer_out = false;  // the output of the last layer itself (a Relu or a bias Add may follow)
};

class NetworkReader {
 public:
  NetworkReader(const ::onnx::GraphProto& g, const std::map<std::string, Const>& consts, int64_t opset,
                const std::string& name, uint32_t channels, uint32_t steps, const std::string& resolved)
      : g_(g), consts_(consts), opset_(opset), name_(name), channels_(channels), steps_(steps), resolved_(resolved) {
    for (int i = 0; i < g.node_size(); ++i)
      for (const std::string& o : g.node(i).output()) producer_[o] = i;
  }

  std::vector<LayerSpec> Read(const std::string& output, const std::string& input, uint32_t* out_features) {
    std::vector<int> chain;
    std::string at = output;
    while (at != input) {
      auto p = producer_.find(at);
      if (p == producer_.end()) Fail(name_, "graph output '" + output + "' depends on '" + at + "', which no node computes");
      if (chain.size() > static_cast<size_t>(g_.node_size())) Fail(name_, "the graph has a cycle");
      chain.push_back(p->second);
      at = ComputedInput(p->second);
    }
    std::reverse(chain.begin(), chain.end());
    Value v;
    v.c = channels_;
    v.t = steps_;
    layers_.clear();
    for (int i : chain) Apply(i, &v);
    if (v.kind != Value::kFeat) Fail(name_, "graph output '" + output + "' is not [batch, features]: end the network with a Linear (Gemm)");
    *out_features = v.f;
    return layers_;
  }

 private:
  bool IsConst(const std::string& s) const { return consts_.count(s) > 0; }
  const Const& Need(int i, int input) const {
    const auto& n = g_.node(i);
    if (input >= n.input_size() || !IsConst(n.input(input))) Bad(i, "input " + std::to_string(input) + " must be a constant (an initializer)");
    return consts_.at(n.input(input));
  }

  // The one non-constant input of node i.
  std::string ComputedInput(int i) const {
    const auto& n = g_.node(i);
    std::vector<std::string> computed;
    for (const std::string& s : n.input())
      if (!s.empty() && !IsConst(s)) computed.push_back(s);
    // A Reshape's shape computed at run time (x.view(x.size(0), -1)) is refused by Apply, by name.
    if ((n.op_type() == "Reshape" || n.op_type() == "Squeeze") && n.input_size() > 0 && !IsConst(n.input(0))) {
      return n.input(0);
    }
    if (n.op_type() == "Constant") Bad(i, "a Constant cannot be a network's output");
    if (computed.size() != 1) {
      Bad(i, "has " + std::to_string(computed.size()) +
                 " computed inputs; trajcast reads chains in which each node takes one computed tensor "
                 "(the rest initializers or Constants)");
    }
    return computed[0];
  }

  [[noreturn]] void Bad(int i, const std::string& why) const {
    Fail(name_, detail::NodeLabel(g_.node(i), i, opset_) + ": " + why);
  }

  void Apply(int i, Value* v);
  void Conv(int i, Value* v);
  void Pool(int i, Value* v);
  void Flatten(int i, Value* v, const std::vector<int64_t>* shape);
  void Dense(int i, Value* v, const Const& w, bool trans_b, double alpha);

  const ::onnx::GraphProto& g_;
  const std::map<std::string, Const>& consts_;
  int64_t opset_;
  std::string name_;
  uint32_t channels_, steps_;
  std::string resolved_;  // how dynamic input dimensions were taken, for shape mismatches
  std::map<std::string, int> producer_;
  std::vector<LayerSpec> layers_;
};

void NetworkReader::Apply(int i, Value* v) {
  const auto& n = g_.node(i);
  const std::string& op = n.op_type();
  if (!n.domain().empty() && n.domain() != "ai.onnx") Bad(i, "operator domain '" + n.domain() + "' is not supported");
  const bool was_layer_out = v->layer_out;
  v->layer_out = false;
  if (op == "Identity" || op == "Dropout") {
    v->layer_out = was_layer_out;
  } else if (op == "Conv") {
    Conv(i, v);
  } else if (op == "Relu") {
    if (!was_layer_out || layers_.empty() || layers_.back().activation != formats::Activation::kLinear ||
        layers_.back().kind == LayerKind::kGlobalMaxPool1D || layers_.back().kind == LayerKind::kFlatten) {
      Bad(i, "a Relu must follow a Conv or a Linear (Gemm, MatMul + Add) directly");
    }
    layers_.back().activation = formats::Activation::kRelu;
    v->layer_out = true;
  } else if (op == "MaxPool" || op == "GlobalMaxPool" || op == "ReduceMax") {
    Pool(i, v);
  } else if (op == "Flatten") {
    const int64_t axis = detail::IntAttr(n, "axis", 1);
    if (axis != 1 && !(v->kind != Value::kFeat && axis == -2)) Bad(i, "axis " + std::to_string(axis) + ": only axis 1 (keep the batch) is read");
    Flatten(i, v, nullptr);
  } else if (op == "Reshape" || op == "Squeeze") {
    std::vector<int64_t> shape;
    if (op == "Reshape") {
      if (n.input_size() < 2 || !IsConst(n.input(1))) {
        Bad(i, "the shape is computed at run time; use a constant shape (x.reshape(-1, F) or nn.Flatten())");
      }
      for (double d : consts_.at(n.input(1)).data) shape.push_back(detail::ToInt(d));
    } else {
      std::vector<int64_t> axes = detail::IntsAttr(n, "axes");
      if (n.input_size() > 1) {
        for (double d : Need(i, 1).data) axes.push_back(detail::ToInt(d));
      }
      if (v->kind != Value::kPooled || axes.size() != 1 || (axes[0] != 2 && axes[0] != -1)) {
        Bad(i, "only a Squeeze of the pooled time axis (axes [2] of [batch, channels, 1]) is read");
      }
    }
    Flatten(i, v, op == "Reshape" ? &shape : nullptr);
  } else if (op == "Gemm") {
    if (v->kind != Value::kFeat) Bad(i, "a Gemm needs [batch, features]; flatten or pool first");
    if (detail::IntAttr(n, "transA", 0) != 0) Bad(i, "transA = 1 is not read");
    const double alpha = detail::FloatAttr(n, "alpha", 1.0f), beta = detail::FloatAttr(n, "beta", 1.0f);
    Dense(i, v, Need(i, 1), detail::IntAttr(n, "transB", 0) != 0, alpha);
    if (n.input_size() > 2 && !n.input(2).empty()) {
      const Const& c = Need(i, 2);
      LayerSpec& l = layers_.back();
      if (c.Size() != 1 && c.Size() != l.out) Bad(i, "bias C has " + std::to_string(c.Size()) + " values, " + std::to_string(l.out) + " outputs");
      for (uint32_t o = 0; o < l.out; ++o) l.bias[o] = detail::ToFloat(beta * c.data[c.Size() == 1 ? 0 : o], name_);
    }
  } else if (op == "MatMul") {
    if (v->kind != Value::kFeat) Bad(i, "a MatMul needs [batch, features]; flatten or pool first");
    if (!IsConst(n.input(1))) Bad(i, "the right-hand side must be a constant weight matrix [in, out]");
    Dense(i, v, consts_.at(n.input(1)), false, 1.0);
  } else if (op == "Add") {
    const std::string& other = IsConst(n.input(0)) ? n.input(0) : n.input(1);
    if (!was_layer_out || layers_.empty() || layers_.back().kind != LayerKind::kDense ||
        layers_.back().activation != formats::Activation::kLinear || !IsConst(other)) {
      Bad(i, "an Add is read only as the bias of a MatMul or Gemm (a constant added to its output)");
    }
    const Const& c = consts_.at(other);
    LayerSpec& l = layers_.back();
    if (c.Size() != 1 && c.Size() != l.out) Bad(i, "adds " + std::to_string(c.Size()) + " values to " + std::to_string(l.out) + " outputs");
    for (uint32_t o = 0; o < l.out; ++o) l.bias[o] += detail::ToFloat(c.data[c.Size() == 1 ? 0 : o], name_);
    v->layer_out = true;
  } else {
    Bad(i, "operator not supported (docs/ONNX.md lists Conv, Relu, MaxPool, GlobalMaxPool, ReduceMax, Flatten, "
           "Reshape, Squeeze, Gemm, MatMul, Add, Identity, Constant)");
  }
}

void NetworkReader::Conv(int i, Value* v) {
  const auto& n = g_.node(i);
  if (v->kind != Value::kSeq) Bad(i, "a Conv after the pool or flatten is not read");
  const Const& w = Need(i, 1);
  const std::vector<int64_t> ks = detail::IntsAttr(n, "kernel_shape");
  if (w.dims.size() != 3 || ks.size() > 1) {
    Bad(i, "a " + std::to_string(std::max<size_t>(w.dims.size(), 2) - 2) +
               "-D convolution (weight rank " + std::to_string(w.dims.size()) + "); only 1-D convolutions (Conv1d) are read");
  }
  const auto out = static_cast<uint32_t>(w.dims[0]), in = static_cast<uint32_t>(w.dims[1]), k = static_cast<uint32_t>(w.dims[2]);
  if (out < 1 || out > kMaxChannels || k < 1 || k > kMaxKernelSize) {
    Bad(i, "weight [" + std::to_string(w.dims[0]) + ", " + std::to_string(w.dims[1]) + ", " + std::to_string(w.dims[2]) +
               "] is beyond the runtime's limits (" + std::to_string(kMaxChannels) + " channels, kernel " +
               std::to_string(kMaxKernelSize) + ")");
  }
  if (detail::IntAttr(n, "group", 1) != 1) Bad(i, "group " + std::to_string(detail::IntAttr(n, "group", 1)) + ": grouped convolutions are not read");
  for (int64_t d : detail::IntsAttr(n, "dilations"))
    if (d != 1) Bad(i, "dilation " + std::to_string(d) + ": only dilation 1 is read");
  for (int64_t s : detail::IntsAttr(n, "strides"))
    if (s != 1) Bad(i, "stride " + std::to_string(s) + ": only stride 1 is read");
  if (in != v->c) Bad(i, "weight [" + std::to_string(out) + ", " + std::to_string(in) + ", " + std::to_string(k) + "] takes " + std::to_string(in) + " channels, the input has " + std::to_string(v->c) + resolved_);
  if (!ks.empty() && ks[0] != k) Bad(i, "kernel_shape disagrees with the weight");
  // The runtime's zero 'same' padding: (k - 1) / 2 on the left, the rest on the right.
  const int64_t left = (k - 1) / 2, right = k - 1 - left;
  const std::string pad = detail::StringAttr(n, "auto_pad", "NOTSET");
  std::vector<int64_t> pads = detail::IntsAttr(n, "pads");
  if (pads.empty()) pads = {0, 0};
  const bool ok = pad == "SAME_UPPER" || (pad == "SAME_LOWER" && left == right) ||
                  ((pad == "NOTSET" || pad == "VALID") && pads.size() == 2 && pads[0] == left && pads[1] == right && (pad == "NOTSET" || k == 1));
  if (!ok) {
    Bad(i, "padding " + pad + " [" + std::to_string(pads[0]) + ", " + std::to_string(pads.size() > 1 ? pads[1] : 0) +
               "] with kernel " + std::to_string(k) + ": the runtime keeps the length, zero padding [" + std::to_string(left) + ", " +
               std::to_string(right) + "] (Conv1d(padding=" + std::to_string(left) + ") for an odd kernel)");
  }
  LayerSpec l;
  l.kind = LayerKind::kConv1D;
  l.in = in;
  l.out = out;
  l.kernel_size = k;
  l.weights.resize(size_t{out} * k * in);
  for (uint32_t o = 0; o < out; ++o)
    for (uint32_t c = 0; c < in; ++c)
      for (uint32_t j = 0; j < k; ++j) l.weights[(size_t{o} * k + j) * in + c] = detail::ToFloat(w.data[(size_t{o} * in + c) * k + j], name_);
  l.bias.assign(out, 0.0f);
  if (n.input_size() > 2 && !n.input(2).empty()) {
    const Const& b = Need(i, 2);
    if (b.Size() != out) Bad(i, "bias has " + std::to_string(b.Size()) + " values, " + std::to_string(out) + " output channels");
    for (uint32_t o = 0; o < out; ++o) l.bias[o] = detail::ToFloat(b.data[o], name_);
  }
  layers_.push_back(std::move(l));
  v->c = out;
  v->layer_out = true;
}

void NetworkReader::Pool(int i, Value* v) {
  const auto& n = g_.node(i);
  if (v->kind != Value::kSeq) Bad(i, "a pool needs [batch, channels, time]");
  if (n.output_size() > 1 && !n.output(1).empty()) Bad(i, "the Indices output is not read");
  bool keep = true;
  if (n.op_type() == "MaxPool") {
    const std::vector<int64_t> ks = detail::IntsAttr(n, "kernel_shape");
    if (ks.size() != 1) Bad(i, "a " + std::to_string(ks.size()) + "-D MaxPool; only a 1-D pool over the whole window is read");
    if (ks[0] != v->t) Bad(i, "kernel " + std::to_string(ks[0]) + " over " + std::to_string(v->t) + " steps: only a pool over the whole window (kernel = trajcast.alpha) is read");
    for (int64_t p : detail::IntsAttr(n, "pads"))
      if (p != 0) Bad(i, "padding is not read");
    for (int64_t d : detail::IntsAttr(n, "dilations"))
      if (d != 1) Bad(i, "dilation " + std::to_string(d) + " is not read");
    if (detail::StringAttr(n, "auto_pad", "NOTSET") != "NOTSET" && detail::StringAttr(n, "auto_pad", "NOTSET") != "VALID") Bad(i, "auto_pad is not read");
  } else if (n.op_type() == "ReduceMax") {
    std::vector<int64_t> axes = detail::IntsAttr(n, "axes");
    if (axes.size() != 1 || (axes[0] != 2 && axes[0] != -1)) Bad(i, "only a ReduceMax over the time axis (axes [2]) is read");
    keep = detail::IntAttr(n, "keepdims", 1) != 0;
  }
  LayerSpec l;
  l.kind = LayerKind::kGlobalMaxPool1D;
  layers_.push_back(l);
  v->kind = keep ? Value::kPooled : Value::kFeat;
  v->f = v->c;
}

// Flatten, Squeeze, Reshape: to [N, F]; a Reshape of features to [N, F / 2, 2] (an output layout) too.
void NetworkReader::Flatten(int i, Value* v, const std::vector<int64_t>* shape) {
  const uint32_t total = v->kind == Value::kSeq ? v->c * v->t : v->kind == Value::kPooled ? v->c : v->f;
  if (shape != nullptr) {
    std::vector<int64_t> s = *shape;
    bool ok = s.size() >= 2 && (s[0] == -1 || s[0] == 0 || s[0] == 1);
    int64_t known = 1, unknown = 0;
    for (size_t d = 1; ok && d < s.size(); ++d) {
      if (s[d] == -1) ++unknown;
      else if (s[d] > 0 && s[d] <= (int64_t{1} << 24) && known <= (int64_t{1} << 24)) known *= s[d];
      else ok = false;
    }
    if (s[0] == -1 && unknown > 0) ok = false;
    ok = ok && unknown <= 1 && (unknown ? total % known == 0 : known == total);
    ok = ok && (s.size() == 2 || (v->kind == Value::kFeat && s.size() == 3 && (s[2] == 2 || (s[2] == -1 && total / known == 2))));
    if (!ok) Bad(i, "shape is not [batch, " + std::to_string(total) + "] (nor [batch, steps, 2] after the last Linear)");
  }
  if (v->kind == Value::kSeq) {
    LayerSpec l;
    l.kind = LayerKind::kFlatten;
    layers_.push_back(l);
    v->flat_ct = true;
  }
  if (v->kind != Value::kFeat) v->f = total;
  v->kind = Value::kFeat;
}

void NetworkReader::Dense(int i, Value* v, const Const& w, bool trans_b, double alpha) {
  if (w.dims.size() != 2) Bad(i, "the weight must be a matrix");
  const auto in = static_cast<uint32_t>(trans_b ? w.dims[1] : w.dims[0]), out = static_cast<uint32_t>(trans_b ? w.dims[0] : w.dims[1]);
  if (in != v->f) Bad(i, "takes " + std::to_string(in) + " features, its input has " + std::to_string(v->f) + resolved_);
  if (out < 1 || out > kMaxChannels * kMaxAlpha) Bad(i, "has " + std::to_string(out) + " outputs, beyond the runtime's limits");
  LayerSpec l;
  l.kind = LayerKind::kDense;
  l.in = in;
  l.out = out;
  l.weights.resize(size_t{out} * in);
  l.bias.assign(out, 0.0f);
  for (uint32_t o = 0; o < out; ++o) {
    for (uint32_t j = 0; j < in; ++j) {
      // ONNX's flattened index j = c * T + t is the runtime's t * C + c.
      const uint32_t r = v->flat_ct ? (j % v->t) * v->c + j / v->t : j;
      l.weights[size_t{o} * in + r] = detail::ToFloat(alpha * w.data[trans_b ? size_t{o} * in + j : size_t{j} * out + o], name_);
    }
  }
  layers_.push_back(std::move(l));
  v->f = out;
  v->flat_ct = false;
  v->layer_out = true;
}

// The input [batch, C, T] against the metadata: C = the input features, T = alpha. Returns, for
// the messages of the layers that then disagree, how dynamic dimensions were resolved ("" if none).
std::string CheckInput(const ::onnx::ValueInfoProto& in, const formats::ModelSpec& s, const std::string& name) {
  const std::string label = "input '" + in.name() + "'";
  if (!in.type().has_tensor_type()) Fail(name, label + " is not a tensor");
  const auto& tt = in.type().tensor_type();
  if (tt.elem_type() != ::onnx::TensorProto::FLOAT) {
    Fail(name, label + " has element type " +
                   ::onnx::TensorProto::DataType_Name(static_cast<::onnx::TensorProto::DataType>(tt.elem_type())) +
                   "; float32 is read (model.float() before export)");
  }
  if (!tt.has_shape() || tt.shape().dim_size() != 3) {
    Fail(name, label + " has rank " + (tt.has_shape() ? std::to_string(tt.shape().dim_size()) : std::string("unknown")) +
                   "; [batch, channels, time] (rank 3) is read");
  }
  const uint32_t want[3] = {0, static_cast<uint32_t>(s.input_features.size()), s.alpha};
  const char* what[3] = {"batch", "channels", "time"};
  const char* key[3] = {"", "trajcast.input_features", "trajcast.alpha"};
  std::string resolved;
  for (int d = 1; d < 3; ++d) {
    const auto& dim = tt.shape().dim(d);
    if (dim.has_dim_value()) {
      if (dim.dim_value() != want[d]) {
        Fail(name, label + " dimension " + std::to_string(d) + " (" + what[d] + ") is " + std::to_string(dim.dim_value()) +
                       ", metadata key '" + key[d] + "' says " + std::to_string(want[d]));
      }
    } else {
      resolved += std::string(resolved.empty() ? "" : ", ") + label + " dimension " + std::to_string(d) + " ('" +
                  dim.dim_param() + "') is dynamic, taken as " + key[d] + " = " + std::to_string(want[d]);
    }
  }
  return resolved.empty() ? "" : " (" + resolved + ")";
}

}  // namespace

OnnxModel ReadOnnx(const std::vector<uint8_t>& bytes, const std::string& name, const nlohmann::json* meta) {
  const ::onnx::ModelProto m = detail::LoadModel(bytes.data(), bytes.size(), name);
  std::vector<std::pair<std::string, std::string>> props;
  for (const auto& p : m.metadata_props()) props.emplace_back(p.key(), p.value());
  OnnxModel r;
  r.opset = detail::DefaultOpset(m);
  r.name = name;
  r.sha256 = host::Sha256Hex(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  r.producer = m.producer_name() + (m.producer_version().empty() ? "" : " " + m.producer_version());
  r.spec = detail::ReadMetadata(props, meta, name);
  formats::ModelSpec& s = r.spec;
  const auto& g = m.graph();
  const ::onnx::ValueInfoProto& input = detail::GraphInput(g, name);
  if (s.alpha > kMaxAlpha || s.beta - s.alpha > kMaxHorizon) {
    Fail(name, "metadata key 'trajcast.alpha': alpha " + std::to_string(s.alpha) + " and horizon " +
                   std::to_string(s.beta - s.alpha) + " must be at most " + std::to_string(kMaxAlpha) + " and " +
                   std::to_string(kMaxHorizon));
  }
  const std::string resolved = CheckInput(input, s, name);
  r.input_channels = static_cast<uint32_t>(s.input_features.size());
  const std::map<std::string, Const> consts = detail::Constants(g, name);
  NetworkReader reader(g, consts, r.opset, name, r.input_channels, s.alpha, resolved);
  if (g.output_size() == 0) Fail(name, "the graph has no outputs");
  const uint32_t horizon = s.beta - s.alpha;
  uint32_t step = 0;
  for (int o = 0; o < g.output_size(); ++o) {
    formats::NetworkSpec net;
    uint32_t features = 0;
    net.layers = reader.Read(g.output(o).name(), input.name(), &features);
    if (features % 2 != 0 || features == 0) Fail(name, "graph output '" + g.output(o).name() + "' has " + std::to_string(features) + " values; 2 per step (x, y) are read");
    net.first_step = step;
    net.output_steps = features / 2;
    if (s.strategy != Strategy::kIterative) {
      step += net.output_steps;
      if (step == horizon) step = 0;  // the next ensemble member starts over
    } else if (net.output_steps != 1) {
      // The iterative network predicts one step, which the runtime rolls out over the horizon.
      Fail(name, "metadata key 'trajcast.strategy': 'iterative' needs outputs of 2 values (one step), '" +
                     g.output(o).name() + "' has " + std::to_string(features));
    }
    s.networks.push_back(std::move(net));
  }
  const size_t per_member = s.networks.size() / s.ensemble_size;
  if (s.networks.size() % s.ensemble_size != 0 || step != 0) {
    Fail(name, "metadata key 'trajcast.beta': the graph's " + std::to_string(g.output_size()) +
                   " output(s) do not cover the horizon beta - alpha = " + std::to_string(horizon) + " steps " +
                   std::to_string(s.ensemble_size) + " time(s) (trajcast.ensemble_size)");
  }
  if (s.strategy != Strategy::kIndependent && per_member != 1) {
    Fail(name, std::string("metadata key 'trajcast.strategy': '") + formats::StrategyName(s.strategy) +
                   "' has one network per member, the graph has " + std::to_string(per_member) + " outputs per member");
  }
  if (s.strategy == Strategy::kIndependent && per_member < 2) {
    Fail(name, "metadata key 'trajcast.strategy': 'independent' needs one output per block of steps, the graph has one");
  }
  return r;
}

}  // namespace trajcast::onnx_io
