#include "kernels/reference/reference.h"

namespace trajcast::internal::reference {
namespace {

#include "kernels/kernel_entries.inc"

}  // namespace

const KernelSet& Kernels() {
  // Constant-initialised: no guard variable, no dynamic initialisation.
  static constexpr KernelSet kSet{"scalar", 1, kEntries, sizeof kEntries / sizeof kEntries[0]};
  return kSet;
}

}  // namespace trajcast::internal::reference
