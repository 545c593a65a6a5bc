#include "firmware_sim/report.h"

#include <cmath>

#include "formats/model_file.h"

namespace trajcast::firmware_sim {

namespace {

using json = nlohmann::ordered_json;

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json Means(const ErrorMeans& m) {
  return json{{"ade", Number(m.ade)}, {"fde", Number(m.fde)}, {"ade_forecasts", m.ade_count},
              {"fde_forecasts", m.fde_count}};
}

json Latency(const LatencyStats& l) {
  return json{{"median", l.median}, {"p99", l.p99}, {"p999", l.p999}, {"max", l.max}, {"mean", l.mean}, {"min", l.min}};
}

// Only the statuses that occurred, by their stable names.
json Statuses(const StatusCounts& counts) {
  json out = json::object();
  for (size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] != 0) out[StatusName(static_cast<Status>(static_cast<int32_t>(i)))] = counts[i];
  }
  return out;
}

json Timing(const SimResult& r, const Feed& feed) {
  return {{"late_frames", r.late_frames},
          {"forecast_cost_estimate_us", r.forecast_cost_estimate_us},
          {"batch_cost_estimate_us", r.batch_cost_estimate_us},
          {"batch_fallback_frames", r.batch_fallback_frames},
          {"worst_frame",
           {{"index", r.worst.index},
            {"sequence", feed.sequences.at(r.worst.sequence)},
            {"source_frame", r.worst.source_frame},
            {"latency_us", r.worst.latency_us},
            {"observations", r.worst.observations},
            {"forecasts", r.worst.forecasts},
            {"degraded", r.worst.degraded}}},
          {"histogram", {{"bin_edges_us", r.histogram.edges_us}, {"counts", r.histogram.counts}}}};
}

json Counts(const SimResult& r) {
  return {{"observations", r.observations},
          {"network_forecasts", r.network_forecasts},
          {"network_calls", r.network_calls},
          {"batch_unrequested_forecasts", r.batch_unrequested_forecasts},
          {"degraded_forecasts", r.degraded_forecasts},
          {"unscored_forecasts", r.unscored_forecasts},
          {"refused_observations", r.refused_observations},
          {"refused_vehicles", r.refused_vehicles},
          {"evictions", r.evictions},
          {"history_restarts", r.history_restarts},
          {"end_of_sequence_removals", r.end_of_sequence_removals},
          {"mirror_mismatches", r.mirror_mismatches},
          {"observe_status", Statuses(r.observe_status)},
          {"forecast_errors", Statuses(r.forecast_status)},
          {"remove_status", Statuses(r.remove_status)}};
}

json Faults(const SimResult& r, const ReportInputs& in) {
  return {{"seed", in.faults.seed},
          {"settings",
           {{"drop", in.faults.drop},
            {"nan", in.faults.nan},
            {"duplicate", in.faults.duplicate},
            {"shuffle", in.faults.shuffle},
            {"id_switch", in.faults.id_switch},
            {"burst", in.faults.burst}}},
          {"injected",
           {{"dropped", r.injected.dropped},
            {"nan", r.injected.nan},
            {"duplicated", r.injected.duplicated},
            {"shuffled", r.injected.shuffled},
            {"id_switches", r.injected.id_switches},
            {"burst_vehicles", r.injected.burst_vehicles},
            {"burst_observations", r.injected.burst_observations}}}};
}

json Vehicles(const SimResult& r, const Feed& feed) {
  json vehicles = json::array();
  for (size_t v = 0; v < r.vehicles.size(); ++v) {
    const VehicleResult& vr = r.vehicles[v];
    const FeedVehicle& fv = feed.vehicles[v];
    vehicles.push_back({{"id", v},
                        {"sequence", feed.sequences.at(fv.sequence)},
                        {"track_id", fv.track_id},
                        {"origin", VehicleOriginName(fv.origin)},
                        {"observations", vr.observations},
                        {"accepted", vr.accepted},
                        {"refused", vr.refused},
                        {"forecasts", vr.forecasts},
                        {"degraded", vr.degraded},
                        {"ade", Number(vr.error.ade)},
                        {"fde", Number(vr.error.fde)},
                        {"scored_forecasts", vr.error.ade_count}});
  }
  return vehicles;
}

}  // namespace

const std::vector<std::string>& RequiredReportKeys() {
  static const std::vector<std::string> keys = {
      "frames", "forecasts", "vehicles_max", "deadline_us", "deadline_misses", "degraded_forecasts",
      "latency_us", "work_per_forecast", "heap_allocations_after_init", "arena_bytes", "ade", "fde"};
  return keys;
}

json ReportJson(const SimResult& r, const Feed& feed, const ReportInputs& in) {
  json j;
  // ---- the keys the issue lists ----
  j["frames"] = r.frames;
  j["forecasts"] = r.forecasts;
  j["vehicles_max"] = r.vehicles_max;
  j["deadline_us"] = r.deadline_us;
  j["deadline_misses"] = r.deadline_misses;
  j["degraded_forecasts"] = r.degraded_forecasts;
  j["latency_us"] = Latency(r.latency);
  j["work_per_forecast"] = {{"multiply_adds", r.work_per_forecast.multiply_adds},
                            {"kernel_calls", r.work_per_forecast.kernel_calls},
                            {"network_calls", r.work_per_forecast.network_calls},
                            {"constant", r.work_constant}};
  j["heap_allocations_after_init"] = r.heap_allocations_after_init;
  j["arena_bytes"] = r.arena_bytes;
  j["ade"] = Number(r.all.ade);
  j["fde"] = Number(r.all.fde);

  // ---- context and detail ----
  j["inputs"] = {{"model", in.model_path},
                 {"tracks", in.tracks_path},
                 {"tracks_format", in.tracks_format},
                 {"sequences", feed.sequences},
                 {"clean_observations", feed.clean_observations}};
  j["model"] = {{"alpha", r.model.alpha},
                {"beta", r.model.beta},
                {"horizon", r.model.horizon},
                {"strategy", formats::StrategyName(r.model.strategy)},
                {"networks", r.model.num_networks},
                {"ensemble_size", r.model.ensemble_size},
                {"method", in.model_method},
                {"tool_version", in.model_tool_version},
                {"created_utc", in.model_created_utc}};
  j["settings"] = {{"fps", r.fps},
                   {"max_vehicles", r.max_vehicles},
                   {"every", r.every},
                   {"evict_after", r.evict_after},
                   {"realtime", r.realtime},
                   {"degraded_mode", r.degraded_mode},
                   {"forecast_mode", r.batch ? "batch" : "single"}};
  j["kernel_path"] = r.kernel_path;
  j["network_form"] = r.model.folded ? "folded" : "layers";
  j["weights"] = Forecaster::WeightTypeName(r.model.weights);
  j["arena"] = {{"bytes", r.arena_bytes}, {"required_bytes", r.arena_required_bytes},
                {"used_bytes", r.arena_used_bytes}};
  j["heap"] = {{"allocations_after_init", r.heap_allocations_after_init},
               {"counter_verified", r.allocation_counter_verified},
               {"method", r.allocation_counter_method}};
  j["forecast_latency_us"] = Latency(r.forecast_latency);
  j["batch_capacity"] = r.model.batch_capacity;
  j["timing"] = Timing(r, feed);
  j["counts"] = Counts(r);
  j["faults"] = Faults(r, in);
  j["accuracy"] = {{"all", Means(r.all)},
                   {"network", Means(r.network)},
                   {"degraded", Means(r.degraded)},
                   {"constant_velocity_baseline", Means(r.cv_baseline)}};
  j["vehicles"] = Vehicles(r, feed);
  return j;
}

}  // namespace trajcast::firmware_sim
