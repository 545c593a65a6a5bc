// report.json of a replay (keys documented in firmware_sim/README.md).
#ifndef TRAJCAST_FIRMWARE_SIM_REPORT_H_
#define TRAJCAST_FIRMWARE_SIM_REPORT_H_

#include <nlohmann/json.hpp>
#include <string>

#include "firmware_sim/feed.h"
#include "firmware_sim/simulator.h"

namespace trajcast::firmware_sim {

// Where the replay came from (echoed in the report).
struct ReportInputs {
  std::string model_path, tracks_path, tracks_format;  // format: "tracks_csv" or "kitti"
  std::string model_method, model_tool_version, model_created_utc;  // provenance, may be empty
  FaultOptions faults;
};

// The report; NaN figures (nothing scored) are written as null.
nlohmann::ordered_json ReportJson(const SimResult& result, const Feed& feed, const ReportInputs& inputs);

// The keys the issue requires at the top level of report.json, in its order.
const std::vector<std::string>& RequiredReportKeys();

}  // namespace trajcast::firmware_sim

#endif  // TRAJCAST_FIRMWARE_SIM_REPORT_H_
