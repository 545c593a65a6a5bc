// Size limits shared by ValidateConfig and Cnn::Load (internal to trajcast_nn), so a corrupt
// checkpoint header cannot ask for absurd allocations.
#ifndef TRAJCAST_TOOLCHAIN_NN_LIMITS_H_
#define TRAJCAST_TOOLCHAIN_NN_LIMITS_H_

#include <cstdint>

namespace trajcast::nn::detail {

constexpr uint32_t kMaxLayers = 256;
constexpr uint32_t kMaxWidth = 1u << 16;

}  // namespace trajcast::nn::detail

#endif  // TRAJCAST_TOOLCHAIN_NN_LIMITS_H_
