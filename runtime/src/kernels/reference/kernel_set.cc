#include "kernels/reference/reference.h"

namespace trajcast::internal::reference {

const KernelSet& Kernels() {
  // Constant-initialised: no guard variable, no dynamic initialisation.
  static constexpr KernelSet kSet{"reference", &Conv1D, &Dense, &GlobalMaxPool};
  return kSet;
}

}  // namespace trajcast::internal::reference
