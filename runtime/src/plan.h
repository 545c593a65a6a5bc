// The validated model, as the forecaster runs it. Built by model_check.cc (the only translation
// unit that reads the FlatBuffers schema) into the arena; pointers to weights point into the
// caller's model bytes. Everything here has been checked: shapes chain, sizes agree, values finite.
//
// Arena map (each part 16-byte aligned, in this order):
//   [Plan][NetworkPlan x networks][LayerPlan x layers][VehicleSlot x max_vehicles]
//   [history: max_vehicles x alpha x 2 floats][scratch: scratch_arena_bytes]
// scratch = [activation A][activation B][rollout window: alpha x 2 floats]
#ifndef TRAJCAST_RUNTIME_PLAN_H_
#define TRAJCAST_RUNTIME_PLAN_H_

#include <cstddef>
#include <cstdint>

#include "kernels/kernels.h"
#include "trajcast/forecaster.h"

namespace trajcast::internal {

enum class OpKind : uint8_t { kConv1D, kDense, kGlobalMaxPool1D };

struct LayerPlan {
  OpKind kind;
  Activation activation;
  uint32_t in;           // channels (Conv1D, pool) or features (Dense)
  uint32_t out;
  uint32_t kernel_size;  // Conv1D only
  const float* weights;  // in the model bytes; layout as in kernels.h
  const float* bias;
};

struct NetworkPlan {
  uint32_t first_step;
  uint32_t output_steps;
  uint32_t first_layer;  // index into Plan::layers
  uint32_t num_layers;
};

struct Plan {
  ModelInfo info;
  bool relative_to_last;
  float input_mean[2], input_std[2], output_mean[2], output_std[2];
  const NetworkPlan* networks;  // [info.num_networks]
  const LayerPlan* layers;      // all networks' layers, network after network
  uint32_t num_layers;
  const KernelSet* kernels;
  size_t activation_floats;  // capacity of each of the two activation buffers
};

struct VehicleSlot {
  uint32_t id;
  uint32_t last_frame;
  uint32_t count;  // consecutive observations held, at most alpha
  uint32_t head;   // ring index of the next write
  bool used;
};

// Rounds n up to a multiple of kArenaAlignment.
constexpr size_t AlignUp(size_t n) { return (n + kArenaAlignment - 1) / kArenaAlignment * kArenaAlignment; }

// What a verified model needs, before any arena exists.
struct ModelSizes {
  uint32_t num_networks;
  uint32_t num_layers;
  uint32_t alpha;
  size_t activation_floats;
  uint64_t scratch_bytes;   // what the runtime plans (compare with the file's field)
  uint64_t stored_scratch;  // what the file says
};

// Verifies the bytes (FlatBuffers verifier, then every semantic check) and measures them.
Status CheckModel(const uint8_t* model, size_t model_size, ModelSizes* sizes);

// Bytes of every arena part, in map order.
struct ArenaLayout {
  size_t plan, networks, layers, slots, history, scratch, total;
};
ArenaLayout LayoutFor(const ModelSizes& sizes, uint32_t max_vehicles);

// Fills plan, network and layer tables (already carved out of the arena) from a model that
// CheckModel accepted.
void BuildPlan(const uint8_t* model, const ModelSizes& sizes, Plan* plan, NetworkPlan* networks,
               LayerPlan* layers);

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_PLAN_H_
