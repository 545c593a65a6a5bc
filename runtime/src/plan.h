// The validated model, as the forecaster runs it. Built by model_check.cc (the only translation
// unit that reads the FlatBuffers schema) into the arena; pointers to weights point into the
// caller's model bytes. Everything here has been checked: shapes chain, sizes agree, values finite.
// Verify (model_check.cc) -> plan (planner.cc, from each op's prepare step in ops.h) -> run
// (forecaster.cc, each layer's eval step through the kernel bound to it at Init).
//
// Arena map (each part 16-byte aligned, in this order):
//   [Plan][NetworkPlan x networks][LayerPlan x layers][VehicleSlot x max_vehicles]
//   [history: max_vehicles x alpha x C floats][scratch: scratch_arena_bytes]
// scratch = [activation A x batch][activation B x batch][window (alpha x C floats) x batch]
//   C = input channels: 2 = (x, y), or 4 = (x, y, w, h) with box inputs (schema 1.3; 2-channel
//   models plan exactly as before).
//   batch = 1 for layer-by-layer models (the same scratch as schema 1.0 planned), kFoldedBatch
//   when every network is folded (ForecastAll then runs up to that many vehicles per call).
#ifndef TRAJCAST_RUNTIME_PLAN_H_
#define TRAJCAST_RUNTIME_PLAN_H_

#include <cstddef>
#include <cstdint>

#include "kernels/kernels.h"
#include "trajcast/forecaster.h"

namespace trajcast::internal {

inline constexpr uint32_t kFoldedBatch = 16;
inline constexpr uint32_t kMaxWindow = 4096;  // folded op: taps per position

enum class OpKind : uint8_t { kConv1D, kDense, kGlobalMaxPool1D, kFoldedConvPool };
enum class Residual : uint8_t { kNone = 0, kConstantVelocity = 1 };

struct LayerPlan {
  OpKind kind;
  Activation activation;
  uint32_t in;           // channels (Conv1D, pool, folded) or features (Dense)
  uint32_t out;
  uint32_t kernel_size;  // Conv1D only
  const float* weights;  // in the model bytes; layout as in kernels.h (folded, Dense: Float32 ops)
  const float* bias;
  const uint16_t* weights_f16;  // FoldedConvPool and (schema 1.5) Dense: Float16 ops
  // FoldedConvPool only:
  uint32_t window, window_left;
  const uint32_t* kernel_of_step;
  const int8_t* weights_i8;     // Int8 files (schema 1.4), with
  const float* scales;          //   [num_kernels][out] per-channel scales
  uint32_t num_kernels;
  WeightLayout layout;          // of weights / weights_f16 / weights_i8 (Conv1D and FoldedConvPool)
  uint64_t multiply_adds;       // per vehicle, from the op's prepare step
  // Bound at Init from the chosen kernel set (one of them, by kind).
  Conv1DFn conv1d;
  DenseFn dense;
  GlobalMaxPoolFn global_max_pool;
  FoldedFn folded;
};

struct NetworkPlan {
  uint32_t first_step;
  uint32_t output_steps;
  uint32_t first_layer;  // index into Plan::layers
  uint32_t num_layers;
  uint64_t multiply_adds;  // per vehicle: the sum of its layers'
};

struct Plan {
  ModelInfo info;
  bool relative_to_last;
  Residual residual;
  uint32_t velocity_span;
  uint32_t input_channels;  // 2 or 4 (schema 1.3 input_features)
  float input_mean[4], input_std[4], output_mean[2], output_std[2];  // input_*: [input_channels]
  const NetworkPlan* networks;  // [info.num_networks]
  const LayerPlan* layers;      // all networks' layers, network after network
  uint32_t num_layers;
  const KernelSet* kernels;
  size_t activation_floats;  // per vehicle, capacity of each of the two activation buffers
  uint32_t batch;            // vehicles per network call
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
  uint32_t input_channels;   // 2 or 4
  size_t activation_floats;  // largest op output (or the input window), per vehicle
  bool all_folded;           // no Conv1D layer in any network
  uint32_t batch;
  uint64_t scratch_bytes;   // what the runtime plans (compare with the file's field)
  uint64_t stored_scratch;  // what the file says
};

// Verifies the bytes (FlatBuffers verifier, then every semantic check) and measures them with
// each op's prepare step; calls PlanScratch. (model_check.cc)
Status CheckModel(const uint8_t* model, size_t model_size, ModelSizes* sizes);

// ---- planner.cc: the one place the arena is planned --------------------------------------------
// Fills sizes->batch and sizes->scratch_bytes from the rest of sizes.
void PlanScratch(ModelSizes* sizes);
// Floats between one vehicle's activation buffer and the next (16-byte aligned).
size_t ActivationStride(size_t activation_floats);
size_t WindowStride(uint32_t alpha, uint32_t channels);

// Bytes of every arena part, in map order.
struct ArenaLayout {
  size_t plan, networks, layers, slots, history, scratch, total;
};
ArenaLayout LayoutFor(const ModelSizes& sizes, uint32_t max_vehicles);

// Binds each layer's eval step to a kernel of `set` (layers too narrow for its vectors take the
// scalar one) and records the set in the plan.
void BindKernels(const KernelSet& set, Plan* plan, LayerPlan* layers);

// Fills plan, network and layer tables (already carved out of the arena) from a model that
// CheckModel accepted. (model_check.cc)
void BuildPlan(const uint8_t* model, const ModelSizes& sizes, Plan* plan, NetworkPlan* networks,
               LayerPlan* layers);

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_PLAN_H_
