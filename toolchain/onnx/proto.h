// Inside toolchain/onnx: the protobuf side shared by the mapper (graph.cc) and the evaluator
// (eval.cc): load and check a ModelProto, read constant tensors and attributes. Not for other parts.
#ifndef TRAJCAST_TOOLCHAIN_ONNX_PROTO_H_
#define TRAJCAST_TOOLCHAIN_ONNX_PROTO_H_

#include <onnx/onnx_pb.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace trajcast::onnx_io::detail {

// A constant tensor, row-major, widened to double (float, double, int32, int64 element types).
struct Const {
  std::vector<int64_t> dims;
  std::vector<double> data;
  size_t Size() const;
};

// Parses bytes as a ModelProto and refuses what no graph of ours can be: not a model (truncated,
// other bytes), no graph, local functions (a PyTorch 2 dynamo export), external data, a default
// domain opset outside [kMinOpset, kMaxOpset]. Throws "<name>: ...".
::onnx::ModelProto LoadModel(const void* data, size_t size, const std::string& name);

// The default domain's opset (0 when absent).
int64_t DefaultOpset(const ::onnx::ModelProto& m);

// Every initializer and Constant node output by name. Throws on an unreadable tensor.
std::map<std::string, Const> Constants(const ::onnx::GraphProto& g, const std::string& name);

// The graph's one real input (graph.input minus the initializers). Throws when there are none or
// several.
const ::onnx::ValueInfoProto& GraphInput(const ::onnx::GraphProto& g, const std::string& name);

Const ReadTensor(const ::onnx::TensorProto& t, const std::string& where);

// "node 3 'name' (Conv, opset 13)", for messages.
std::string NodeLabel(const ::onnx::NodeProto& n, int index, int64_t opset);

const ::onnx::AttributeProto* FindAttr(const ::onnx::NodeProto& n, const std::string& attr);
int64_t IntAttr(const ::onnx::NodeProto& n, const std::string& attr, int64_t fallback);
float FloatAttr(const ::onnx::NodeProto& n, const std::string& attr, float fallback);
std::vector<int64_t> IntsAttr(const ::onnx::NodeProto& n, const std::string& attr);
std::string StringAttr(const ::onnx::NodeProto& n, const std::string& attr, const std::string& fallback);

[[noreturn]] inline void Fail(const std::string& name, const std::string& problem) {
  throw std::runtime_error(name + ": " + problem);
}

// A constant's value as an index or dimension: integers beyond +-2^40 (no dimension of ours) and
// non-numbers become -2, which every caller refuses (a plain cast of them would be undefined).
inline int64_t ToInt(double v) { return v >= -1099511627776.0 && v <= 1099511627776.0 ? static_cast<int64_t>(v) : -2; }

// A weight as float; a finite value beyond float's range is refused (its cast would be undefined).
inline float ToFloat(double v, const std::string& name) {
  if (std::isfinite(v) && std::fabs(v) > 3.4028234663852886e38) Fail(name, "a weight beyond float32's range");
  return static_cast<float>(v);
}

}  // namespace trajcast::onnx_io::detail

#endif  // TRAJCAST_TOOLCHAIN_ONNX_PROTO_H_
