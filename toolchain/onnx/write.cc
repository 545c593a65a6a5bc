// WriteOnnx and `trajcast export --format onnx`: the layer form as an ONNX graph of the ops the
// importer reads (Conv, Relu, GlobalMaxPool, Flatten, Gemm with transB), one output per network.
#include <cstring>
#include <sstream>

#include "formats/atomic_file.h"
#include "host/version.h"
#include "toolchain/onnx/meta.h"
#include "toolchain/onnx/onnx.h"
#include "toolchain/onnx/proto.h"

namespace trajcast::onnx_io {
namespace {

using formats::LayerKind;

class GraphWriter {
 public:
  explicit GraphWriter(::onnx::GraphProto* g) : g_(g) {}

  void Init(const std::string& name, const std::vector<int64_t>& dims, const std::vector<float>& v) {
    ::onnx::TensorProto* t = g_->add_initializer();
    t->set_name(name);
    t->set_data_type(::onnx::TensorProto::FLOAT);
    for (int64_t d : dims) t->add_dims(d);
    t->set_raw_data(std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float)));  // little-endian hosts
  }

  ::onnx::NodeProto* Node(const std::string& op, const std::vector<std::string>& in, const std::string& out) {
    ::onnx::NodeProto* n = g_->add_node();
    n->set_op_type(op);
    n->set_name(out);
    for (const std::string& s : in) n->add_input(s);
    n->add_output(out);
    return n;
  }

  static void Ints(::onnx::NodeProto* n, const char* name, const std::vector<int64_t>& v) {
    auto* a = n->add_attribute();
    a->set_name(name);
    a->set_type(::onnx::AttributeProto::INTS);
    for (int64_t x : v) a->add_ints(x);
  }
  static void Int(::onnx::NodeProto* n, const char* name, int64_t v) {
    auto* a = n->add_attribute();
    a->set_name(name);
    a->set_type(::onnx::AttributeProto::INT);
    a->set_i(v);
  }

 private:
  ::onnx::GraphProto* g_;
};

void SetShape(::onnx::ValueInfoProto* v, const std::string& name, const std::vector<int64_t>& dims) {
  v->set_name(name);
  auto* tt = v->mutable_type()->mutable_tensor_type();
  tt->set_elem_type(::onnx::TensorProto::FLOAT);
  for (int64_t d : dims) {
    auto* dim = tt->mutable_shape()->add_dim();
    if (d < 0) dim->set_dim_param("batch");
    else dim->set_dim_value(d);
  }
}

// long: one branch per layer kind of the layer form
std::string WriteNetwork(GraphWriter& w, const formats::NetworkSpec& net, const std::string& prefix, std::string cur,
                         int64_t channels, int64_t steps) {
  bool flat_ct = false;  // the previous node was a Flatten of [N, C, T]
  for (size_t i = 0; i < net.layers.size(); ++i) {
    const formats::LayerSpec& l = net.layers[i];
    const std::string id = prefix + "layer" + std::to_string(i);
    if (l.kind == LayerKind::kConv1D) {
      const int64_t k = l.kernel_size, left = (k - 1) / 2;
      std::vector<float> weights(l.weights.size());
      for (uint32_t o = 0; o < l.out; ++o)
        for (uint32_t c = 0; c < l.in; ++c)
          for (uint32_t j = 0; j < l.kernel_size; ++j)
            weights[(size_t{o} * l.in + c) * k + j] = l.weights[formats::ConvWeightIndex(l.weight_layout, k, l.in, o, j, c)];
      w.Init(id + ".weight", {l.out, l.in, k}, weights);
      w.Init(id + ".bias", {l.out}, l.bias);
      ::onnx::NodeProto* n = w.Node("Conv", {cur, id + ".weight", id + ".bias"}, id + "/Conv");
      GraphWriter::Ints(n, "kernel_shape", {k});
      GraphWriter::Ints(n, "pads", {left, k - 1 - left});
      GraphWriter::Ints(n, "strides", {1});
      GraphWriter::Ints(n, "dilations", {1});
      GraphWriter::Int(n, "group", 1);
      cur = id + "/Conv";
      channels = l.out;
    } else if (l.kind == LayerKind::kGlobalMaxPool1D) {
      w.Node("GlobalMaxPool", {cur}, id + "/GlobalMaxPool");
      GraphWriter::Int(w.Node("Flatten", {id + "/GlobalMaxPool"}, id + "/Flatten"), "axis", 1);
      cur = id + "/Flatten";
    } else if (l.kind == LayerKind::kFlatten) {
      GraphWriter::Int(w.Node("Flatten", {cur}, id + "/Flatten"), "axis", 1);
      cur = id + "/Flatten";
      flat_ct = true;
    } else if (l.kind == LayerKind::kDense && l.weight_type == formats::WeightType::kFloat32) {
      std::vector<float> weights(l.weights.size());
      for (uint32_t o = 0; o < l.out; ++o)
        for (uint32_t j = 0; j < l.in; ++j) {
          // ONNX flattens [C, T] C-major: column c * T + t holds the runtime's t * C + c.
          const size_t r = flat_ct ? static_cast<size_t>((j % steps) * channels + j / steps) : j;
          weights[size_t{o} * l.in + j] = l.weights[size_t{o} * l.in + r];
        }
      flat_ct = false;
      w.Init(id + ".weight", {l.out, l.in}, weights);
      w.Init(id + ".bias", {l.out}, l.bias);
      GraphWriter::Int(w.Node("Gemm", {cur, id + ".weight", id + ".bias"}, id + "/Gemm"), "transB", 1);
      cur = id + "/Gemm";
    } else {
      throw std::runtime_error("WriteOnnx writes the layer form in fp32 (Conv1D, GlobalMaxPool1D, Flatten, Dense); "
                               "this model holds a folded or reduced-precision layer (export it with --no-fold, fp32)");
    }
    if ((l.kind == LayerKind::kConv1D || l.kind == LayerKind::kDense) && l.activation == formats::Activation::kRelu) {
      w.Node("Relu", {cur}, id + "/Relu");
      cur = id + "/Relu";
    }
  }
  return cur;
}

}  // namespace

std::vector<uint8_t> WriteOnnx(const formats::ModelSpec& spec, const std::string& graph_name) {
  ::onnx::ModelProto m;
  m.set_ir_version(7);  // what opset 13 goes with
  m.set_producer_name("trajcast");
  m.set_producer_version(kToolVersion);
  auto* op = m.add_opset_import();
  op->set_domain("");
  op->set_version(kWriteOpset);
  for (const auto& [k, v] : detail::WriteMetadata(spec)) {
    auto* p = m.add_metadata_props();
    p->set_key(k);
    p->set_value(v);
  }
  ::onnx::GraphProto* g = m.mutable_graph();
  g->set_name(graph_name);
  const int64_t channels = spec.input_features.size() == 4 ? 4 : 2;
  SetShape(g->add_input(), "input", {-1, channels, spec.alpha});
  GraphWriter w(g);
  for (size_t j = 0; j < spec.networks.size(); ++j) {
    const std::string prefix = spec.networks.size() == 1 ? "" : "net" + std::to_string(j) + "/";
    const std::string out = WriteNetwork(w, spec.networks[j], prefix, "input", channels, spec.alpha);
    const std::string name = spec.networks.size() == 1 ? "forecast" : "forecast_" + std::to_string(j);
    w.Node("Identity", {out}, name);
    SetShape(g->add_output(), name, {-1, 2 * static_cast<int64_t>(spec.networks[j].output_steps)});
  }
  std::string bytes;
  if (!m.SerializeToString(&bytes)) throw std::runtime_error("cannot serialise the ONNX model");
  return std::vector<uint8_t>(bytes.begin(), bytes.end());
}

std::vector<std::string> ExportOnnx(const std::vector<uint8_t>& model_file, const std::string& out, double tolerance) {
  const formats::ModelSpec spec = formats::ParseModelFile(model_file);
  const std::vector<uint8_t> bytes = WriteOnnx(spec);
  // The round trip: the file imported back (folded where linear, as `import onnx` does) forecasts
  // what the model file does, on every kernel path.
  const OnnxModel back = ReadOnnx(bytes, out);
  std::vector<std::string> lines;
  const std::vector<uint8_t> imported = BuildModel(back, true, &lines);
  const Windows w = MakeWindows(16, spec.alpha, back.input_channels, 2);
  const std::vector<double> graph = ReferenceForecasts(bytes, back, w);
  Comparison worst, vs_graph;
  for (KernelPath k : {KernelPath::kScalar, KernelPath::kAvx2, KernelPath::kAvx512, KernelPath::kNeon, KernelPath::kCortexM7}) {
    if (!Forecaster::KernelPathAvailable(k)) continue;
    const std::vector<float> original = RuntimeForecasts(model_file, w, k);
    const std::vector<double> want(original.begin(), original.end());
    const Comparison c = Compare(RuntimeForecasts(imported, w, k), want, w), g = Compare(original, graph, w);
    worst.max_relative = std::max(worst.max_relative, c.max_relative);
    worst.max_abs_px = std::max(worst.max_abs_px, c.max_abs_px);
    vs_graph.max_relative = std::max(vs_graph.max_relative, g.max_relative);
  }
  std::ostringstream line;
  line << "round trip: " << out << " imported back forecasts as the model on " << w.count
       << " windows within " << worst.max_relative << " relative (max abs " << worst.max_abs_px << " px), limit "
       << tolerance << "; the model vs the ONNX graph in double: " << vs_graph.max_relative << " relative";
  if (!(worst.max_relative <= tolerance)) throw std::runtime_error(line.str() + ": FAILED; " + out + " not written");
  formats::WriteFileAtomically(out, bytes);
  return {"wrote " + out + " (" + std::to_string(bytes.size()) + " bytes, ONNX opset " + std::to_string(kWriteOpset) + ")",
          line.str() + ": OK"};
}

}  // namespace trajcast::onnx_io
