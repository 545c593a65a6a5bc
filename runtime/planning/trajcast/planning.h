// trajcast runtime: the arena planner, for host tools (the exporter, formats::BuildModelFile).
// Not installed and not part of the ECU API: an integrator only needs RequiredArenaBytes.
//
// The runtime plans the arena in one place (runtime/src/planner.cc: each op's prepare step states
// its scratch from shapes alone); Init calls it, and so does the exporter through this header, to
// store the size in the file's scratch_arena_bytes, which Init then checks.
#ifndef TRAJCAST_PLANNING_H_
#define TRAJCAST_PLANNING_H_

#include <cstddef>
#include <cstdint>

#include "trajcast/status.h"

namespace trajcast::planning {

// The scratch bytes the runtime plans for this model: what the exporter stores in the file's
// scratch_arena_bytes. Verifies everything but that field.
Status PlanScratchBytes(const uint8_t* model, size_t model_size, uint64_t* bytes);

}  // namespace trajcast::planning

#endif  // TRAJCAST_PLANNING_H_
