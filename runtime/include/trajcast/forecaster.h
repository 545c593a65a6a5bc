// trajcast runtime: the forecaster (C++ API). The C API in trajcast.h wraps this class.
//
// Ownership and lifetime: the caller owns the model bytes, the arena and the Forecaster object.
// Model bytes and arena must outlive the Forecaster and stay unchanged: weights are read in place
// from the model bytes, vehicle histories and activations live in the arena. Nothing here ever
// calls the heap, throws, or reads a clock. Not thread-safe: one Forecaster per thread.
//
// Two phases, as TFLite Micro: Init validates everything (FlatBuffers verifier, then semantics:
// identifier, version, shape chain, sizes, finite weights, arena size), so that Observe and
// Forecast run bounded loops over data already known to be good.
//
// Vehicles: at most max_vehicles ids at once, each with a ring buffer of its last alpha positions
// (and box sizes, for a model with box inputs).
//  - Observe(id, frame, x, y) on an unknown id takes a free slot, or returns kCapacityFull.
//  - A model with box inputs (input_features [X, Y, BoxWidth, BoxHeight];
//    info().input_channels == 4) is fed with ObserveBox(id, frame, x, y, w, h); Observe returns
//    kBoxRequired there and stores nothing. On a 2-channel model ObserveBox checks the box and
//    stores x, y only. Non-finite or negative w, h return kNonFiniteInput, nothing stored.
//  - Frames must increase per vehicle (kOutOfOrderFrame otherwise, nothing stored); a gap
//    (frame > last + 1) restarts the history with this observation, as the trainer cuts tracks
//    at gaps. Non-finite positions return kNonFiniteInput and are not stored.
//  - A vehicle is ready once it has alpha consecutive observations.
//  - Remove(id) and EvictStale(frame, max_age) free slots; the caller decides when.
//
// Forecast output: [horizon][2] floats, (x, y) per future step, in the pixels of the input. For an
// ensemble model (schema 1.6, info().ensemble_size K > 1) every forecast call runs the K members
// and writes the mean of their [horizon][2] pixels (summed in member order, divided by K); the
// running sum lives in the arena's scratch, so nothing else changes for the caller.
#ifndef TRAJCAST_FORECASTER_H_
#define TRAJCAST_FORECASTER_H_

#include <cstddef>
#include <cstdint>

#include "trajcast/status.h"

namespace trajcast {

enum class Strategy : uint8_t { kJoint = 0, kIndependent = 1, kIterative = 2 };

// Which kernels run the layers (same values as tc_kernels). kAuto: the fastest path this build
// carries and this CPU runs, or the one fixed at build time (CMake TRAJCAST_RUNTIME_KERNELS).
// kCortexM7: Armv7E-M DSP (SMLAD) and FPv5 kernels, carried only by a Cortex-M7 build.
enum class KernelPath : uint8_t { kAuto = 0, kScalar = 1, kAvx2 = 2, kAvx512 = 3, kNeon = 4, kCortexM7 = 5 };

// How a model's weights are stored (same values as the schema's WeightType and tc_weight_type).
// Layer-form networks are always fp32; a folded network is fp32, fp16 or int8 with one scale per
// kernel and output channel, as chosen at export (--weights), its dense layers then fp16.
enum class WeightType : uint8_t { kFloat32 = 0, kFloat16 = 1, kInt8 = 2 };

// Version of the model schema this runtime reads (schemas/trajcast_model.fbs; what each minor
// version added, and what an older runtime does with a newer file: schemas/README.md).
inline constexpr uint16_t kSchemaMajor = 1;
inline constexpr uint16_t kSchemaMinor = 7;

// Limits checked at Init; they bound every loop.
inline constexpr uint32_t kMaxAlpha = 256;
inline constexpr uint32_t kMaxHorizon = 256;
inline constexpr uint32_t kMaxChannels = 8192;
inline constexpr uint32_t kMaxKernelSize = 64;
inline constexpr uint32_t kMaxLayersPerNetwork = 64;
inline constexpr uint32_t kMaxNetworks = 64;  // in the file: every ensemble member's together
// Members of an ensemble (schema 1.6, Model.ensemble_size); the trainer's --ensemble limit. Each
// member costs one forecast's work, so K members take K times the time of one.
inline constexpr uint32_t kMaxEnsembleSize = 32;
inline constexpr uint32_t kMaxVehicles = 4096;
inline constexpr size_t kArenaAlignment = 16;
inline constexpr size_t kModelAlignment = 8;  // FlatBuffers aligns the uint64 fields to 8

struct ModelInfo {
  uint32_t alpha = 0;    // observations per forecast
  uint32_t beta = 0;     // alpha + horizon
  uint32_t horizon = 0;  // forecast steps; output is 2 * horizon floats
  Strategy strategy = Strategy::kJoint;
  uint32_t num_networks = 0;         // in the file: ensemble_size members x num_networks / ensemble_size
  uint64_t scratch_arena_bytes = 0;  // per-model part of the arena
  bool folded = false;               // every network is in the folded form (FoldedConvPool)
  uint32_t batch_capacity = 1;       // vehicles ForecastAll runs together per network call
  uint32_t input_channels = 2;       // per observed step: 2 = (x, y), 4 = (x, y, w, h) (ObserveBox)
  WeightType weights = WeightType::kFloat32;  // the least precise weights of any network
  size_t arena_bytes = 0;  // the arena Init needs for the max_vehicles given to Verify or Init
  // Schema 1.6: members whose forecasts (pixels) are averaged, 1 for a single network set. Each
  // member runs num_networks / ensemble_size networks; the work per forecast is that times K.
  uint32_t ensemble_size = 1;
};

// Work done by the last Forecast (all vehicles for ForecastAll), taken from the plan Init made
// (per vehicle: each layer's multiply-adds and one kernel call per layer, times the vehicles).
// It is a function of the model alone, never of the values, which is what makes latency
// deterministic.
struct Work {
  uint64_t multiply_adds = 0;
  uint32_t kernel_calls = 0;
  uint32_t network_calls = 0;
  // Bytes of model weights, biases and scales the kernels read, each layer's once per network
  // call (a batch of vehicles shares them): the memory traffic a forecast needs when none of the
  // model is in cache. A batched ForecastAll reads fewer per vehicle than single Forecasts.
  uint64_t weight_bytes = 0;
};

struct ForecastEntry {
  uint32_t vehicle_id = 0;
  Status status = Status::kOk;
  uint32_t output_offset = 0;  // first float of this vehicle's [horizon][2] block
};

namespace internal {
struct Plan;  // the validated model: layers bound to kernels (defined in runtime/src)
struct VehicleSlot;
}  // namespace internal

class Forecaster {
 public:
  Forecaster() = default;
  Forecaster(const Forecaster&) = delete;
  Forecaster& operator=(const Forecaster&) = delete;

  // Verifies the model exactly as Init does, without an arena, and describes it: alpha, beta,
  // strategy, input channels, form, weights, and the arena bytes Init needs for max_vehicles.
  // A host tool (or an ECU at start-up) reads a model through this one call. *info is written
  // only on success.
  static Status Verify(const uint8_t* model, size_t model_size, uint32_t max_vehicles, ModelInfo* info);

  // Verify's arena_bytes alone.
  static Status RequiredArenaBytes(const uint8_t* model, size_t model_size, uint32_t max_vehicles,
                                   size_t* bytes);

  // Verifies the model (once) and carves the arena. May be called again to re-initialise; on failure
  // the forecaster is left uninitialised. `kernels` other than kAuto forces a path
  // (kKernelUnavailable when this build or CPU cannot run it).
  Status Init(const uint8_t* model, size_t model_size, uint8_t* arena, size_t arena_size,
              uint32_t max_vehicles, KernelPath kernels = KernelPath::kAuto);

  // Whether this build carries `path` and this CPU can run it (kAuto: always true).
  static bool KernelPathAvailable(KernelPath path);
  // "scalar", "avx2", "avx512", "neon"; "auto" for kAuto.
  static const char* KernelPathName(KernelPath path);
  // "fp32", "fp16", "int8".
  static const char* WeightTypeName(WeightType type);

  bool initialized() const { return plan_ != nullptr; }
  // The path Init chose (never kAuto once initialised), and its name ("none" before Init).
  KernelPath kernel_path() const { return kernel_path_; }
  const char* kernel_path_name() const;
  const ModelInfo& info() const { return info_; }
  // Bytes of the arena actually used (== RequiredArenaBytes for the same model and capacity).
  size_t arena_used_bytes() const { return arena_used_; }

  Status Observe(uint32_t vehicle_id, uint32_t frame, float x, float y);
  // x, y: box centre; w, h: box width and height, pixels (finite, >= 0).
  Status ObserveBox(uint32_t vehicle_id, uint32_t frame, float x, float y, float w, float h);
  Status Remove(uint32_t vehicle_id);
  Status EvictStale(uint32_t frame, uint32_t max_age, uint32_t* evicted);

  uint32_t vehicle_count() const;
  uint32_t ready_count() const;
  bool IsReady(uint32_t vehicle_id) const;

  // out: [horizon][2] floats; out_floats must be >= 2 * horizon.
  Status Forecast(uint32_t vehicle_id, float* out, size_t out_floats);

  // Every ready vehicle, in slot order; see tc_forecast_all in trajcast.h.
  Status ForecastAll(ForecastEntry* entries, size_t max_entries, float* out, size_t out_floats,
                     size_t* count);

  // The vehicles named in ids[0 .. n), forecast together as ForecastAll forecasts every ready one
  // (groups of batch_capacity per network call): entries[i] is ids[i]'s, its [horizon][2] block at
  // out + 2 * horizon * i. A vehicle that is not tracked (kUnknownVehicle) or not ready
  // (kTooFewObservations) gets that status in its entry and its block is left as it was. The work
  // is the same per forecast as ever, and vehicles not named cost nothing: an ECU names the ones
  // due this frame. kOutputTooSmall, with nothing forecast, when entries or out cannot hold n.
  Status ForecastSelected(const uint32_t* ids, size_t n, ForecastEntry* entries, size_t max_entries, float* out,
                          size_t out_floats);

  // Streaming form of ForecastAll, without an entries array: start with *cursor = 0; each call
  // forecasts the next ready vehicle after the cursor into out ([horizon][2]) and names it.
  // Returns kUnknownVehicle when no ready vehicle is left (then *cursor is past the end).
  // last_work() accumulates from the call with *cursor == 0.
  Status ForecastNextReady(uint32_t* cursor, uint32_t* vehicle_id, float* out, size_t out_floats,
                           Status* forecast_status);

  const Work& last_work() const { return work_; }

 private:
  // Forecasts n <= batch_capacity slots together; out[i] is slot i's [horizon][2] block.
  void ForecastSlots(const internal::VehicleSlot* const* slots, uint32_t n, float* const* out,
                     Status* statuses);
  // ForecastSlots for one group, each vehicle's status into its entry.
  void ForecastGroup(const internal::VehicleSlot* const* group, float* const* out, ForecastEntry* const* entries,
                     uint32_t n);
  internal::VehicleSlot* FindSlot(uint32_t vehicle_id) const;
  // Stores one observation ([input_channels] values) after the caller's checks.
  Status Store(uint32_t vehicle_id, uint32_t frame, const float* values);

  const internal::Plan* plan_ = nullptr;  // lives in the arena
  internal::VehicleSlot* slots_ = nullptr;  // [max_vehicles_], in the arena
  float* history_ = nullptr;                // [max_vehicles_][alpha][input_channels], in the arena
  float* scratch_ = nullptr;                // scratch_arena_bytes, in the arena
  uint32_t max_vehicles_ = 0;
  size_t arena_used_ = 0;
  KernelPath kernel_path_ = KernelPath::kAuto;
  ModelInfo info_;
  Work work_;
};

}  // namespace trajcast

#endif  // TRAJCAST_FORECASTER_H_
