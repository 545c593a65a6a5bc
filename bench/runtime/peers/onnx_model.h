// The model as ONNX bytes, for ONNX Runtime: a protobuf writer for the few messages needed
// (ModelProto, GraphProto, NodeProto, AttributeProto, TensorProto, ValueInfoProto), field
// numbers from onnx.proto. Graph, opset 13, fixed batch:
//   x [N][2][T] -> (Conv [+ Relu]) x 7 -> GlobalMaxPool -> Flatten -> (Gemm transB [+ Relu]) x 3
//   -> Gemm transB -> y [N][2 * horizon]
// Conv weights are transposed to ONNX's [Cout][Cin][K]; Gemm takes ours, [out][in], as B^T.
#ifndef TRAJCAST_BENCH_RUNTIME_PEERS_ONNX_MODEL_H_
#define TRAJCAST_BENCH_RUNTIME_PEERS_ONNX_MODEL_H_

#include <string>

#include "bench/runtime/model.h"

namespace trajcast::bench {

std::string OnnxModelBytes(const Model& m, uint32_t batch);

}  // namespace trajcast::bench

#endif  // TRAJCAST_BENCH_RUNTIME_PEERS_ONNX_MODEL_H_
