// The arena plan, computed in one place: Init (forecaster.cc) and the exporter
// (trajcast/planning.h, through formats::BuildModelFile) both call it.
#include "kernels/reference/reference.h"
#include "plan.h"
#include "trajcast/planning.h"

namespace trajcast::internal {

size_t ActivationStride(size_t activation_floats) { return AlignUp(activation_floats * sizeof(float)) / sizeof(float); }
size_t WindowStride(uint32_t alpha, uint32_t channels) {
  return AlignUp(static_cast<size_t>(alpha) * channels * sizeof(float)) / sizeof(float);
}

void PlanScratch(ModelSizes* sizes) {
  sizes->batch = sizes->all_folded ? kFoldedBatch : 1;
  sizes->scratch_bytes = sizes->batch * (2 * ActivationStride(sizes->activation_floats) + WindowStride(sizes->alpha, sizes->input_channels)) *
                         sizeof(float);
}

ArenaLayout LayoutFor(const ModelSizes& sizes, uint32_t max_vehicles) {
  ArenaLayout a{};
  a.plan = AlignUp(sizeof(Plan));
  a.networks = AlignUp(sizeof(NetworkPlan) * sizes.num_networks);
  a.layers = AlignUp(sizeof(LayerPlan) * sizes.num_layers);
  a.slots = AlignUp(sizeof(VehicleSlot) * max_vehicles);
  a.history = AlignUp(sizeof(float) * sizes.input_channels * static_cast<size_t>(sizes.alpha) * max_vehicles);
  a.scratch = static_cast<size_t>(sizes.scratch_bytes);
  a.total = a.plan + a.networks + a.layers + a.slots + a.history + a.scratch;
  return a;
}

void BindKernels(const KernelSet& set, Plan* plan, LayerPlan* layers) {
  const KernelSet& scalar = reference::Kernels();
  for (uint32_t i = 0; i < plan->num_layers; ++i) {
    LayerPlan& l = layers[i];
    l.conv1d = nullptr;
    l.dense = nullptr;
    l.global_max_pool = nullptr;
    l.folded = nullptr;
    switch (l.kind) {
      case OpKind::kConv1D:  // plain: a dot product over K x Cin; too short for a vector goes scalar
        if (l.layout == WeightLayout::kBlocked16) {  // vectors over output channels: any Cin
          l.conv1d = set.conv1d_blocked;
        } else {
          l.conv1d = (l.in * l.kernel_size >= set.vector_floats ? set : scalar).conv1d;
        }
        break;
      case OpKind::kDense: {
        const KernelSet& from = l.in >= set.vector_floats ? set : scalar;
        l.dense = l.weights_f16 != nullptr ? from.dense_f16 : from.dense;
        break;
      }
      case OpKind::kGlobalMaxPool1D:
        l.global_max_pool = set.global_max_pool;
        break;
      case OpKind::kFoldedConvPool:
        if (l.layout == WeightLayout::kBlocked16) {
          l.folded = l.weights_i8 != nullptr    ? set.folded_i8_blocked
                     : l.weights_f16 != nullptr ? set.folded_f16_blocked
                                                : set.folded_f32_blocked;
        } else {
          l.folded = l.weights_i8 != nullptr ? set.folded_i8 : l.weights_f16 != nullptr ? set.folded_f16 : set.folded_f32;
        }
        break;
    }
  }
  plan->kernels = &set;
}

}  // namespace trajcast::internal

namespace trajcast::planning {

Status PlanScratchBytes(const uint8_t* model, size_t model_size, uint64_t* bytes) {
  if (bytes == nullptr) return Status::kInvalidArgument;
  internal::ModelSizes sizes{};
  TRAJCAST_RETURN_IF_ERROR(internal::CheckModel(model, model_size, &sizes));
  *bytes = sizes.scratch_bytes;
  return Status::kOk;
}

}  // namespace trajcast::planning
