#include "kernels/reference/reference.h"

namespace trajcast::internal::reference {

const KernelSet& Kernels() {
  // Constant-initialised: no guard variable, no dynamic initialisation.
  static constexpr KernelSet kSet{"scalar", &Conv1D, &Conv1DBlocked, &Dense, &DenseF16, &GlobalMaxPool,
                                  &FoldedF32, &FoldedF16, &FoldedF32Blocked, &FoldedF16Blocked,
                                  &FoldedI8,  &FoldedI8Blocked,  1};
  return kSet;
}

}  // namespace trajcast::internal::reference
