#include "toolchain/onnx/proto.h"

#include <cstring>
#include <limits>
#include <set>

#include "toolchain/onnx/onnx.h"

namespace trajcast::onnx_io::detail {

size_t Const::Size() const {
  size_t n = 1;
  for (int64_t d : dims) n *= static_cast<size_t>(d);
  return n;
}

::onnx::ModelProto LoadModel(const void* data, size_t size, const std::string& name) {
  ::onnx::ModelProto m;
  if (size == 0 || size > static_cast<size_t>(std::numeric_limits<int>::max()) ||
      !m.ParseFromArray(data, static_cast<int>(size))) {
    Fail(name, "not an ONNX model (the bytes do not parse as an onnx.ModelProto: truncated, or another format)");
  }
  if (m.ir_version() < 3 || !m.has_graph() || m.graph().node_size() == 0) {
    Fail(name, "not an ONNX model (ir_version " + std::to_string(m.ir_version()) + ", " +
                   std::to_string(m.has_graph() ? m.graph().node_size() : 0) + " graph nodes)");
  }
  if (m.functions_size() > 0) {
    Fail(name, "holds " + std::to_string(m.functions_size()) + " local function(s) (the first '" +
                   m.functions(0).name() + "' in domain '" + m.functions(0).domain() +
                   "'): a PyTorch 2 dynamo export, which trajcast does not read; export with the TorchScript "
                   "exporter instead: torch.onnx.export(model, x, path, opset_version=17, dynamo=False)");
  }
  const int64_t opset = DefaultOpset(m);
  if (opset < kMinOpset || opset > kMaxOpset) {
    Fail(name, "default-domain opset " + std::to_string(opset) + " is not supported (opsets " +
                   std::to_string(kMinOpset) + " to " + std::to_string(kMaxOpset) +
                   "; pass opset_version=17 to torch.onnx.export)");
  }
  for (const auto& t : m.graph().initializer()) {
    if (t.data_location() == ::onnx::TensorProto::EXTERNAL || t.external_data_size() > 0) {
      std::string where;
      for (const auto& kv : t.external_data())
        if (kv.key() == "location") where = " '" + kv.value() + "'";
      Fail(name, "initializer '" + t.name() + "' is stored in an external data file" + where +
                     "; save the model with every tensor inside it (onnx.save(model, path, "
                     "save_as_external_data=False))");
    }
  }
  return m;
}

int64_t DefaultOpset(const ::onnx::ModelProto& m) {
  for (const auto& o : m.opset_import())
    if (o.domain().empty() || o.domain() == "ai.onnx") return o.version();
  return 0;
}

Const ReadTensor(const ::onnx::TensorProto& t, const std::string& where) {
  Const c;
  size_t n = 1;
  for (int64_t d : t.dims()) {
    if (d < 0 || d > (int64_t{1} << 28)) Fail(where, "tensor '" + t.name() + "' has dimension " + std::to_string(d));
    c.dims.push_back(d);
    n *= static_cast<size_t>(d);
    if (n > (size_t{1} << 28)) Fail(where, "tensor '" + t.name() + "' is too large");
  }
  const std::string& raw = t.raw_data();
  auto take = [&](auto sample, const auto& field) {
    using T = decltype(sample);
    if (!raw.empty()) {
      if (raw.size() != n * sizeof(T)) Fail(where, "tensor '" + t.name() + "' raw_data holds " + std::to_string(raw.size()) + " bytes, its shape needs " + std::to_string(n * sizeof(T)));
      c.data.resize(n);
      for (size_t i = 0; i < n; ++i) {
        T v;
        std::memcpy(&v, raw.data() + i * sizeof(T), sizeof(T));
        c.data[i] = static_cast<double>(v);
      }
    } else {
      if (static_cast<size_t>(field.size()) != n) Fail(where, "tensor '" + t.name() + "' holds " + std::to_string(field.size()) + " values, its shape needs " + std::to_string(n));
      c.data.assign(field.begin(), field.end());
    }
  };
  switch (t.data_type()) {
    case ::onnx::TensorProto::FLOAT: take(float{}, t.float_data()); break;
    case ::onnx::TensorProto::DOUBLE: take(double{}, t.double_data()); break;
    case ::onnx::TensorProto::INT64: take(int64_t{}, t.int64_data()); break;
    case ::onnx::TensorProto::INT32: take(int32_t{}, t.int32_data()); break;
    default:
      Fail(where, "tensor '" + t.name() + "' has element type " +
                      ::onnx::TensorProto::DataType_Name(static_cast<::onnx::TensorProto::DataType>(t.data_type())) +
                      " (float, double, int32 or int64 are read)");
  }
  return c;
}

std::map<std::string, Const> Constants(const ::onnx::GraphProto& g, const std::string& name) {
  std::map<std::string, Const> out;
  for (const auto& t : g.initializer()) out[t.name()] = ReadTensor(t, name);
  for (const auto& n : g.node()) {
    if (n.op_type() != "Constant" || n.output_size() != 1) continue;
    const ::onnx::AttributeProto* v = FindAttr(n, "value");
    if (v != nullptr && v->has_t()) {
      out[n.output(0)] = ReadTensor(v->t(), name);
    } else if ((v = FindAttr(n, "value_ints")) != nullptr) {
      Const c;
      c.dims = {v->ints_size()};
      c.data.assign(v->ints().begin(), v->ints().end());
      out[n.output(0)] = c;
    } else if ((v = FindAttr(n, "value_int")) != nullptr) {
      out[n.output(0)] = Const{{}, {static_cast<double>(v->i())}};
    } else if ((v = FindAttr(n, "value_float")) != nullptr) {
      out[n.output(0)] = Const{{}, {static_cast<double>(v->f())}};
    } else {
      Fail(name, "Constant node '" + n.name() + "' holds no tensor, int or float value");
    }
  }
  return out;
}

const ::onnx::ValueInfoProto& GraphInput(const ::onnx::GraphProto& g, const std::string& name) {
  std::set<std::string> init;
  for (const auto& t : g.initializer()) init.insert(t.name());
  const ::onnx::ValueInfoProto* found = nullptr;
  int count = 0;
  for (const auto& v : g.input()) {
    if (init.count(v.name())) continue;
    found = &v;
    ++count;
  }
  if (count != 1) Fail(name, "the graph has " + std::to_string(count) + " inputs; one, [batch, channels, time], is read");
  return *found;
}

std::string NodeLabel(const ::onnx::NodeProto& n, int index, int64_t opset) {
  std::string s = "node " + std::to_string(index);
  if (!n.name().empty()) s += " '" + n.name() + "'";
  s += " (" + (n.domain().empty() ? "" : n.domain() + ".") + n.op_type() + ", opset " + std::to_string(opset) + ")";
  return s;
}

const ::onnx::AttributeProto* FindAttr(const ::onnx::NodeProto& n, const std::string& attr) {
  for (const auto& a : n.attribute())
    if (a.name() == attr) return &a;
  return nullptr;
}

int64_t IntAttr(const ::onnx::NodeProto& n, const std::string& attr, int64_t fallback) {
  const auto* a = FindAttr(n, attr);
  return a ? a->i() : fallback;
}

float FloatAttr(const ::onnx::NodeProto& n, const std::string& attr, float fallback) {
  const auto* a = FindAttr(n, attr);
  return a ? a->f() : fallback;
}

std::vector<int64_t> IntsAttr(const ::onnx::NodeProto& n, const std::string& attr) {
  const auto* a = FindAttr(n, attr);
  if (!a) return {};
  return std::vector<int64_t>(a->ints().begin(), a->ints().end());
}

std::string StringAttr(const ::onnx::NodeProto& n, const std::string& attr, const std::string& fallback) {
  const auto* a = FindAttr(n, attr);
  return a ? a->s() : fallback;
}

}  // namespace trajcast::onnx_io::detail
