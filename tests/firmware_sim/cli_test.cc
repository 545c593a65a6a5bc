// The firmware_sim executable end to end: the report and its keys, the PNG, KITTI labels, and the
// bad-input exits (clear message, non-zero exit, no report written).
#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "firmware_sim/cli.h"
#include "formats/kitti_labels.h"
#include "firmware_sim/report.h"
#include "formats/atomic_file.h"
#include "tests/firmware_sim/sim_fixtures.h"
#include "tests/support/shared_data.h"

namespace {

using namespace trajcast::firmware_sim;
using namespace trajcast::firmware_sim::testing;
namespace fs = std::filesystem;

// One label file's text parsed the way --kitti reads it (Car, Van, Truck).
trajcast::formats::TracksFile KittiText(const std::string& text, const std::string& sequence, const std::string& name) {
  trajcast::formats::TracksFile f;
  trajcast::formats::ParseKittiLabels(text, sequence, name, trajcast::formats::DefaultKittiClasses(), &f);
  return f;
}

struct Outcome {
  int exit_code = -1;
  std::string err;
};

// Runs the executable with args; stdout is discarded, stderr captured.
Outcome RunTool(const std::string& dir, const std::string& args) {
  const std::string err_path = dir + "/stderr.txt";
  const std::string cmd = std::string(FIRMWARE_SIM_EXE) + " " + args + " >/dev/null 2>" + err_path;
  const int status = std::system(cmd.c_str());
  Outcome o;
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_path);
  std::stringstream ss;
  ss << in.rdbuf();
  o.err = ss.str();
  return o;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A model and a tracks CSV written into dir.
struct Inputs {
  std::string dir, model, tracks, report;
  explicit Inputs(const std::string& name) : dir(TempDir(name)) {
    model = dir + "/model.tcm";
    tracks = dir + "/tracks.csv";
    report = dir + "/report.json";
    trajcast::formats::WriteFileAtomically(model, SmallModelBytes());
    trajcast::formats::WriteTracksCsv(
        tracks, Tracks({LinearTrack(1, 0, 39), LinearTrack(2, 5, 39, 400, 100, -2, 1), LinearTrack(7, 0, 20, 50)}));
  }
  std::string Base() const { return "--model " + model + " --tracks " + tracks + " --report " + report; }
};

}  // namespace

TEST_SUITE("firmware_sim.cli") {
  TEST_CASE("a replay writes report.json with every required key") {
    Inputs in("report_keys");
    const Outcome o = RunTool(in.dir, in.Base() + " --max-vehicles 4 --seed 3 --drop 0.05 --burst 3");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const nlohmann::json j = nlohmann::json::parse(ReadText(in.report));
    for (const std::string& key : RequiredReportKeys()) CHECK_MESSAGE(j.contains(key), key);
    for (const char* key : {"median", "p99", "p999", "max"}) CHECK(j["latency_us"].contains(key));
    for (const char* key : {"multiply_adds", "kernel_calls", "network_calls"}) CHECK(j["work_per_forecast"].contains(key));
    CHECK(j["frames"] == 40);
    CHECK(j["heap_allocations_after_init"] == 0);
    CHECK(j["heap"]["counter_verified"] == true);
    CHECK(j["arena_bytes"].get<uint64_t>() > 0);
    CHECK(j["weights"] == "fp32");  // a layer-form model
    CHECK(j["ade"].is_number());
    CHECK(j["faults"]["injected"]["burst_vehicles"] == 3);
    CHECK(j["vehicles"].size() == 6);
    uint64_t total = 0;
    for (const auto& c : j["timing"]["histogram"]["counts"]) total += c.get<uint64_t>();
    CHECK(total == 40);
    CHECK(j["timing"]["histogram"]["bin_edges_us"].size() == j["timing"]["histogram"]["counts"].size() + 1);
    // Written atomically: no temporary left beside it.
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(in.dir)) files += e.path().filename().string().find("report") != std::string::npos;
    CHECK(files == 1);
  }

  TEST_CASE("nothing scored is written as null, not as a number") {
    Inputs in("null_scores");
    const Outcome o = RunTool(in.dir, in.Base() + " --nan 1");
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const nlohmann::json j = nlohmann::json::parse(ReadText(in.report));
    CHECK(j["ade"].is_null());
    CHECK(j["fde"].is_null());
    CHECK(j["forecasts"] == 0);
  }

  TEST_CASE("the latency histogram is drawn as a PNG when asked") {
    Inputs in("png");
    const std::string png = in.dir + "/latency.png";
    const Outcome o = RunTool(in.dir, in.Base() + " --histogram-png " + png);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const std::string bytes = ReadText(png);
    REQUIRE(bytes.size() > 8);
    CHECK(bytes.substr(1, 3) == "PNG");
  }

  TEST_CASE("bad flags are usage errors: exit 2 and no report") {
    Inputs in("bad_flags");
    for (const std::string& extra : std::vector<std::string>{" --drop 1.5", " --nan -0.1", " --every 0", " --max-vehicles 0", " --fps 0", " --deadline-us -3",
          " --no-such-flag", " --kitti " + in.tracks, " --histogram-bins 0", " --burst -1", " --forecast all"}) {
      const Outcome o = RunTool(in.dir, in.Base() + extra);
      CHECK_MESSAGE(o.exit_code == 2, extra);
      CHECK_MESSAGE(!o.err.empty(), extra);
      CHECK_MESSAGE(!fs::exists(in.report), extra);
    }
    const Outcome no_report = RunTool(in.dir, "--model " + in.model + " --tracks " + in.tracks);
    CHECK(no_report.exit_code == 2);
    CHECK(no_report.err.find("--report") != std::string::npos);
    const Outcome no_input = RunTool(in.dir, "--model " + in.model + " --report " + in.report);
    CHECK(no_input.exit_code == 2);
    CHECK(!fs::exists(in.report));
  }

  TEST_CASE("a missing or corrupt model exits 1, names the runtime's status, and leaves the old report") {
    Inputs in("bad_model");
    trajcast::formats::WriteFileAtomically(in.report, std::string("old"));
    const Outcome missing = RunTool(in.dir, "--model " + in.dir + "/nope.tcm --tracks " + in.tracks + " --report " + in.report);
    CHECK(missing.exit_code == 1);
    CHECK(missing.err.find("nope.tcm") != std::string::npos);

    std::vector<uint8_t> bytes = SmallModelBytes();
    for (size_t i = 8; i < bytes.size(); i += 5) bytes[i] ^= 0xA5;
    const std::string corrupt = in.dir + "/corrupt.tcm";
    trajcast::formats::WriteFileAtomically(corrupt, bytes);
    size_t need = 0;
    const trajcast::Status st = trajcast::Forecaster::RequiredArenaBytes(bytes.data(), bytes.size(), 32, &need);
    REQUIRE(st != trajcast::Status::kOk);
    const Outcome bad = RunTool(in.dir, "--model " + corrupt + " --tracks " + in.tracks + " --report " + in.report);
    CHECK(bad.exit_code == 1);
    CHECK_MESSAGE(bad.err.find(trajcast::StatusName(st)) != std::string::npos, bad.err);
    CHECK(bad.err.find("corrupt.tcm") != std::string::npos);

    const std::string empty = in.dir + "/empty.tcm";
    trajcast::formats::WriteFileAtomically(empty, std::string());
    const Outcome e = RunTool(in.dir, "--model " + empty + " --tracks " + in.tracks + " --report " + in.report);
    CHECK(e.exit_code == 1);
    CHECK(e.err.find(trajcast::StatusName(trajcast::Status::kModelEmpty)) != std::string::npos);
    CHECK(ReadText(in.report) == "old");
  }

  TEST_CASE("a malformed tracks CSV exits 1 with the reader's message") {
    Inputs in("bad_csv");
    const std::string bad = in.dir + "/bad.csv";
    const std::string text = "sequence,track_id,frame,cx,cy,w,h\ns,1,0,10,20,5,5\ns,1,1,abc,20,5,5\n";
    trajcast::formats::WriteFileAtomically(bad, text);
    std::string expect;
    try {
      trajcast::formats::ReadTracksCsv(bad);
    } catch (const std::exception& ex) {
      expect = ex.what();
    }
    REQUIRE(!expect.empty());
    const Outcome o = RunTool(in.dir, "--model " + in.model + " --tracks " + bad + " --report " + in.report);
    CHECK(o.exit_code == 1);
    CHECK_MESSAGE(o.err.find(expect) != std::string::npos, o.err);
    CHECK(!fs::exists(in.report));
  }

  TEST_CASE("a too-small arena exits 1 with a clear message") {
    Inputs in("small_arena");
    const Outcome o = RunTool(in.dir, in.Base() + " --arena-bytes 1024");
    CHECK(o.exit_code == 1);
    CHECK(o.err.find("too small") != std::string::npos);
    CHECK(!fs::exists(in.report));
  }
}

TEST_SUITE("firmware_sim.kitti") {
  TEST_CASE("KITTI labels become vehicle tracks with box centres, other classes are skipped") {
    const std::string text =
        "0 -1 DontCare -1 -1 -10 219.31 188.49 245.5 218.56 -1000 -1000 -1000 -10 -1 -1 -1\n"
        "0 0 Van 0 0 -1.79 296.0 161.0 456.0 293.0 2 1.8 4.4 -4.5 1.8 13.4 -2.1\n"
        "0 1 Pedestrian 0 0 -1.79 10 10 20 40 2 1.8 4.4 -4.5 1.8 13.4 -2.1\n"
        "1 0 Van 0 0 -1.79 298.0 161.0 458.0 293.0 2 1.8 4.4 -4.5 1.8 13.4 -2.1\n"
        "1 2 Car 0 0 -1.79 700 180 760 220 2 1.8 4.4 -4.5 1.8 13.4 -2.1\n";
    const trajcast::formats::TracksFile f = KittiText(text, "0003", "0003.txt");
    REQUIRE(f.tracks.size() == 2);
    CHECK(f.tracks[0].track_id == 0);
    CHECK(f.tracks[0].cls == "van");
    CHECK(f.tracks[0].sequence == "0003");
    REQUIRE(f.tracks[0].observations.size() == 2);
    CHECK(f.tracks[0].observations[1].cx == doctest::Approx(378.0));
    CHECK(f.tracks[0].observations[1].cy == doctest::Approx(227.0));
    CHECK(f.tracks[0].observations[1].w == doctest::Approx(160.0));
    CHECK(f.tracks[1].cls == "car");
  }

  TEST_CASE("a malformed KITTI line is an error naming the file and line") {
    CHECK_THROWS_WITH(KittiText("0 0 Car 0 0 0 1 2 3\n", "x", "x.txt"),
                      doctest::Contains("x.txt:1: expected 17"));
    CHECK_THROWS_WITH(KittiText("\n0 0 Car 0 0 0 1 2 zz 4 1 1 1 1 1 1 1\n", "x", "x.txt"),
                      doctest::Contains("x.txt:2: column 'right'"));
    CHECK_THROWS_WITH(KittiText("0 0 Car 0 0 0 1 2 3 4 1 1 1 1 1 1 1\n0 0 Car 0 0 0 1 2 3 4 1 1 1 1 1 1 1\n", "x",
                                       "x.txt"),
                      doctest::Contains("frame 0 twice"));
  }

  TEST_CASE("a real KITTI sequence replays through the executable with no allocation after Init") {
    TRAJCAST_REQUIRE_SHARED_DATA(labels, "kitti_tracking/label_02/0000.txt");
    const trajcast::formats::TracksFile f = trajcast::formats::ReadKittiLabels(labels);
    REQUIRE(!f.tracks.empty());
    int64_t lo = INT64_MAX, hi = INT64_MIN;
    for (const auto& t : f.tracks) lo = std::min(lo, t.observations.front().frame), hi = std::max(hi, t.observations.back().frame);
    Inputs in("kitti");
    const Outcome o = RunTool(in.dir, "--model " + in.model + " --kitti " + labels + " --fps 10 --report " + in.report);
    REQUIRE_MESSAGE(o.exit_code == 0, o.err);
    const nlohmann::json j = nlohmann::json::parse(ReadText(in.report));
    CHECK(j["frames"] == hi - lo + 1);
    CHECK(j["heap_allocations_after_init"] == 0);
    CHECK(j["forecasts"].get<uint64_t>() > 0);
    CHECK(j["inputs"]["tracks_format"] == "kitti");
  }
}
