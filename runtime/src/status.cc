#include "trajcast/status.h"

namespace trajcast {

const char* StatusName(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kInvalidArgument: return "invalid argument";
    case Status::kNotInitialized: return "not initialized";
    case Status::kModelEmpty: return "model empty";
    case Status::kModelMisaligned: return "model misaligned";
    case Status::kModelWrongIdentifier: return "model wrong identifier";
    case Status::kModelCorrupt: return "model corrupt";
    case Status::kModelWrongVersion: return "model wrong version";
    case Status::kModelBadShape: return "model bad shape";
    case Status::kModelBadStrategy: return "model bad strategy";
    case Status::kModelNonFinite: return "model non-finite";
    case Status::kModelUnsupported: return "model unsupported";
    case Status::kModelTooLarge: return "model too large";
    case Status::kModelArenaMismatch: return "model arena mismatch";
    case Status::kArenaMisaligned: return "arena misaligned";
    case Status::kArenaTooSmall: return "arena too small";
    case Status::kCapacityFull: return "capacity full";
    case Status::kUnknownVehicle: return "unknown vehicle";
    case Status::kTooFewObservations: return "too few observations";
    case Status::kNonFiniteInput: return "non-finite input";
    case Status::kOutOfOrderFrame: return "out-of-order frame";
    case Status::kOutputTooSmall: return "output too small";
    case Status::kNonFiniteOutput: return "non-finite output";
    case Status::kKernelUnavailable: return "kernel path unavailable";
    case Status::kBoxRequired: return "box required";
  }
  return "unknown status";
}

}  // namespace trajcast
