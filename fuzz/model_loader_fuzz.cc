// Runtime model loader on raw bytes: RequiredArenaBytes, Init into an exact arena, forecasts
// when it loads, and the host reader's round trip (fuzz/exercise_model.h lists the invariants).
#include <cstddef>
#include <cstdint>

#include "fuzz/exercise_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  trajcast::fuzz::ExerciseModel(data, size);
  return 0;
}
