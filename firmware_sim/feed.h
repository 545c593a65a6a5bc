// The feed: what the ECU receives, frame by frame. Built once, before the runtime is initialised,
// from a tracks file plus seeded fault injection, so that the replay loop only indexes into it.
//
// Replay frames: the sequences of the tracks file are played one after another, sequences in the
// file's order, each from its first to its last frame (frames without observations included).
// The replay frame index (0, 1, 2, ... over the whole replay) is the frame number the runtime
// sees, so frames always increase and a new sequence never looks like a gap.
//
// Vehicle ids: every (sequence, track_id) gets a dense runtime id 0..V-1 (Feed::vehicles);
// injected identity switches and burst vehicles get fresh ids after those.
//
// Faults (FaultOptions; every probability is per observation, independent, from one seeded
// generator; each observation draws all five numbers, so changing one probability never moves
// the other faults):
//  - id_switch P: the tracker loses identity: from this observation on (never the first of a
//    track) the rest of the track arrives under a fresh id.
//  - drop P:      the observation never arrives (a gap: the runtime restarts the history).
//  - nan P:       x arrives as NaN (the runtime answers kNonFiniteInput and stores nothing).
//  - shuffle P:   the observation arrives one replay frame late, after that frame's observations
//                 (kOutOfOrderFrame for it; the vehicle also misses its own frame). Not applied on
//                 the last frame of a sequence.
//  - duplicate P: the observation arrives twice in a row (kOutOfOrderFrame for the copy).
//  - burst N:     at replay frame burst_frame (default: the middle frame) N extra vehicles appear
//                 at once, each moving at a constant random velocity from a random position inside
//                 the data's bounding box for burst_length frames (cut at the sequence end), with
//                 the data's mean box size. Burst vehicles get no other faults and draw from
//                 their own generator stream.
// Dropped observations are counted but not in the feed; the injected counts are in Feed::injected.
#ifndef TRAJCAST_FIRMWARE_SIM_FEED_H_
#define TRAJCAST_FIRMWARE_SIM_FEED_H_

#include <cstdint>
#include <string>
#include <vector>

#include "formats/tracks_csv.h"

namespace trajcast::firmware_sim {

struct FaultOptions {
  double drop = 0, nan = 0, duplicate = 0, shuffle = 0, id_switch = 0;  // probabilities in [0, 1]
  uint32_t burst = 0;         // extra vehicles appearing at once
  int64_t burst_frame = -1;   // replay frame of the burst; -1: the middle replay frame
  uint32_t burst_length = 50; // frames each burst vehicle lives
  uint64_t seed = 1;
};

enum class VehicleOrigin : uint8_t { kTrack = 0, kIdSwitch = 1, kBurst = 2 };
const char* VehicleOriginName(VehicleOrigin origin);

struct FeedVehicle {
  uint32_t sequence = 0;   // index into Feed::sequences
  int64_t track_id = 0;    // the source track id (burst vehicles: -1, -2, ...)
  VehicleOrigin origin = VehicleOrigin::kTrack;
};

struct FeedObservation {
  uint32_t vehicle = 0;  // runtime vehicle id, index into Feed::vehicles
  uint32_t frame = 0;    // frame stamp (replay frame index) handed to the runtime
  float x = 0, y = 0;    // box centre, pixels (x may be NaN when injected)
  float w = 0, h = 0;    // box width and height, pixels (fed through ObserveBox to box-input models)
};

struct FeedFrame {
  uint32_t sequence = 0;          // index into Feed::sequences
  int64_t source_frame = 0;       // frame number in the source file
  uint32_t first_observation = 0; // this frame's arrivals: observations[first, first + count)
  uint32_t observation_count = 0;
  bool last_of_sequence = false;
};

struct FaultCounts {
  uint64_t dropped = 0, nan = 0, duplicated = 0, shuffled = 0, id_switches = 0;
  uint64_t burst_vehicles = 0, burst_observations = 0;
};

struct Feed {
  std::vector<std::string> sequences;
  std::vector<FeedVehicle> vehicles;
  std::vector<FeedFrame> frames;              // replay order; index == frame stamp
  std::vector<FeedObservation> observations;  // grouped by arrival frame, in arrival order
  uint64_t clean_observations = 0;            // rows in the tracks file
  FaultCounts injected;
};

// Throws std::invalid_argument for probabilities outside [0, 1] or a burst frame outside the
// replay, std::runtime_error when the tracks hold no observation or the replay would exceed
// 2^32 - 2 frames or vehicles.
Feed BuildFeed(const formats::TracksFile& tracks, const FaultOptions& faults);

}  // namespace trajcast::firmware_sim

#endif  // TRAJCAST_FIRMWARE_SIM_FEED_H_
