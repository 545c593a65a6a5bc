// trajcast runtime: status codes (C++). Same values as tc_status in trajcast.h.
#ifndef TRAJCAST_STATUS_H_
#define TRAJCAST_STATUS_H_

#include <cstdint>

namespace trajcast {

enum class Status : int32_t {
  kOk = 0,
  kInvalidArgument = 1,
  kNotInitialized = 2,
  kModelEmpty = 3,
  kModelMisaligned = 4,
  kModelWrongIdentifier = 5,
  kModelCorrupt = 6,
  kModelWrongVersion = 7,
  kModelBadShape = 8,
  kModelBadStrategy = 9,
  kModelNonFinite = 10,
  kModelUnsupported = 11,
  kModelTooLarge = 12,
  kModelArenaMismatch = 13,
  kArenaMisaligned = 14,
  kArenaTooSmall = 15,
  kCapacityFull = 16,
  kUnknownVehicle = 17,
  kTooFewObservations = 18,
  kNonFiniteInput = 19,
  kOutOfOrderFrame = 20,
  kOutputTooSmall = 21,
  kNonFiniteOutput = 22,
  kKernelUnavailable = 23,  // the requested kernel path is not compiled in or the CPU lacks it
  kBoxRequired = 24,        // Observe on a model with box inputs: use ObserveBox (nothing stored)
};

// A stable, human-readable name ("model corrupt"); never null.
const char* StatusName(Status status);

// Returns early from the enclosing function when an expression yields a status other than kOk.
#define TRAJCAST_RETURN_IF_ERROR(expr)                          \
  do {                                                          \
    const ::trajcast::Status trajcast_status_ = (expr);         \
    if (trajcast_status_ != ::trajcast::Status::kOk) return trajcast_status_; \
  } while (0)

}  // namespace trajcast

#endif  // TRAJCAST_STATUS_H_
