// Kernel path selection (see select.cc).
#ifndef TRAJCAST_RUNTIME_KERNELS_SELECT_H_
#define TRAJCAST_RUNTIME_KERNELS_SELECT_H_

#include "kernels/kernels.h"
#include "trajcast/forecaster.h"

namespace trajcast::internal {

// The set for a path, or null when this build does not carry it or the CPU cannot run it.
const KernelSet* KernelSetFor(KernelPath path);
// What kAuto means in this build on this CPU (never kAuto).
KernelPath ResolveAuto();

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_KERNELS_SELECT_H_
