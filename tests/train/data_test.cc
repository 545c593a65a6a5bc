// KITTI import, windowing, splits and metrics.
#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include "formats/tracks_csv.h"
#include "tests/support/shared_data.h"
#include "formats/kitti_labels.h"
#include "toolchain/train/metrics.h"
#include "toolchain/train/windows.h"

namespace tt = trajcast::train;
namespace tf = trajcast::formats;

namespace {

// Three lines of KITTI's 0000.txt format: a DontCare, a Van, a Pedestrian; then the Van again.
constexpr const char* kSample =
    "0 -1 DontCare -1 -1 -10.000000 219.310000 188.490000 245.500000 218.560000 -1000 -1000 -1000 -10 -1 -1 -1\n"
    "0 0 Van 0 0 -1.793451 296.744956 161.752147 455.226042 292.372804 2.0 1.82 4.43 -4.55 1.85 13.41 -2.11\n"
    "0 1 Pedestrian 0 0 -0.9 700 150 720 200 1.7 0.5 0.6 1 1 10 0.1\n"
    "1 0 Van 0 0 -1.793451 300 160 460 290 2.0 1.82 4.43 -4.55 1.85 13.41 -2.11\n"
    "3 0 Van 0 0 -1.793451 310 162 470 292 2.0 1.82 4.43 -4.55 1.85 13.41 -2.11\n";

// A straight track of `n` frames starting at frame f0.
tf::Track Line(const std::string& seq, int64_t id, int64_t f0, int n, float vx = 1, float vy = 0.5f) {
  tf::Track t;
  t.sequence = seq;
  t.track_id = id;
  for (int i = 0; i < n; ++i) {
    tf::Observation o;
    o.frame = f0 + i;
    o.cx = 100 + vx * static_cast<float>(i);
    o.cy = 50 + vy * static_cast<float>(i);
    o.w = 10;
    o.h = 10;
    t.observations.push_back(o);
  }
  return t;
}

}  // namespace

TEST_SUITE("train.kitti") {
  TEST_CASE("the KITTI label sample gives box centres of the selected classes") {
    tf::TracksFile f;
    tf::ParseKittiLabels(kSample, "0000", "sample.txt", tf::DefaultKittiClasses(), &f);
    REQUIRE(f.tracks.size() == 1);
    const tf::Track& t = f.tracks[0];
    CHECK(t.sequence == "0000");
    CHECK(t.track_id == 0);
    CHECK(t.cls == "van");
    REQUIRE(t.observations.size() == 3);
    CHECK(t.observations[0].cx == doctest::Approx((296.744956 + 455.226042) / 2));
    CHECK(t.observations[0].cy == doctest::Approx((161.752147 + 292.372804) / 2));
    CHECK(t.observations[0].w == doctest::Approx(455.226042 - 296.744956));
    CHECK(t.observations[2].frame == 3);
    // The gap at frame 2 cuts the track into two runs.
    CHECK(tf::SplitIntoRuns(f, 1).size() == 2);
  }

  TEST_CASE("pedestrians are kept when asked for, case-insensitively") {
    tf::TracksFile f;
    tf::ParseKittiLabels(kSample, "0000", "sample.txt", {"pedestrian"}, &f);
    REQUIRE(f.tracks.size() == 1);
    CHECK(f.tracks[0].track_id == 1);
  }

  TEST_CASE("a malformed line is reported with its file and line number") {
    tf::TracksFile f;
    const std::string bad = std::string(kSample) + "4 0 Van 0 0 -1.7 310 162 470\n";
    try {
      tf::ParseKittiLabels(bad, "0000", "sample.txt", tf::DefaultKittiClasses(), &f);
      FAIL("no exception");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("sample.txt:6:") == 0);
      CHECK(std::string(e.what()).find("17") != std::string::npos);
    }
    const std::string nan_box = "0 0 Car 0 0 -1.7 abc 162 470 292 2 1 4 1 1 1 1\n";
    CHECK_THROWS_WITH_AS(tf::ParseKittiLabels(nan_box, "0000", "x.txt", {"car"}, &f),
                         doctest::Contains("x.txt:1: column 'left'"), std::runtime_error);
    const std::string dup = "0 0 Car 0 0 -1.7 1 2 3 4 2 1 4 1 1 1 1\n0 0 Car 0 0 -1.7 1 2 3 4 2 1 4 1 1 1 1\n";
    CHECK_THROWS_WITH_AS(tf::ParseKittiLabels(dup, "0000", "d.txt", {"car"}, &f),
                         doctest::Contains("d.txt:2:"), std::runtime_error);
  }

  TEST_CASE("the shared KITTI labels import into tracks with runs of 50 frames") {
    TRAJCAST_REQUIRE_SHARED_DATA(dir, "kitti_tracking/label_02");
    const tf::TracksFile f = tf::ImportKittiDirectory(dir, tf::DefaultKittiClasses());
    CHECK(f.tracks.size() > 100);
    // The data README: 138 vehicle tracks with runs of at least 50 consecutive frames.
    std::set<size_t> tracks_with_run;
    for (const auto& r : tf::SplitIntoRuns(f, 50)) tracks_with_run.insert(r.track_index);
    CHECK(tracks_with_run.size() == 138);
    // It survives the tracks CSV round trip.
    const tf::TracksFile back = tf::ParseTracksCsv(tf::FormatTracksCsv(f), "roundtrip");
    CHECK(back.tracks.size() == f.tracks.size());
  }
}

TEST_SUITE("train.windows") {
  TEST_CASE("windows are cut from runs with the given stride and never cross a gap") {
    tf::TracksFile f;
    tf::Track t = Line("a", 1, 0, 120);
    // Gap after frame 59: frames 60.. become 61..
    for (size_t i = 60; i < t.observations.size(); ++i) t.observations[i].frame += 1;
    f.tracks.push_back(t);
    tt::WindowCounts c;
    // Runs of 60 and 60 frames; beta 50, stride 50: one window each.
    auto w = tt::CutWindows(f, 25, 50, 50, &c);
    CHECK(c.runs == 2);
    REQUIRE(w.size() == 2);
    CHECK(w[0].first_frame == 0);
    CHECK(w[1].first_frame == 61);
    CHECK(w[0].xy.size() == 100);
    CHECK(w[0].xy[2 * 49] == doctest::Approx(149));
    // Stride 5: starts 0,5,10 in each run of 60 (0..10 fit).
    w = tt::CutWindows(f, 25, 50, 5, &c);
    CHECK(w.size() == 6);
    // Failed tracks are skipped.
    f.tracks[0].failed = true;
    CHECK(tt::CutWindows(f, 25, 50, 50, &c).empty());
    CHECK(c.skipped_failed_tracks == 1);
    CHECK_THROWS_WITH_AS(tt::CutWindows(f, 50, 50, 50), doctest::Contains("less than beta"), std::runtime_error);
  }

  TEST_CASE("a sequence split never puts one sequence in two parts and honours the fractions") {
    tf::TracksFile f;
    for (int s = 0; s < 10; ++s) {
      for (int k = 0; k < 3; ++k) f.tracks.push_back(Line("seq" + std::to_string(s), k, 0, 100 + 50 * s));
    }
    const auto w = tt::CutWindows(f, 25, 50, 50);
    tt::SplitOptions o;
    o.seed = 7;
    const tt::Split s = tt::SplitWindows(w, o);
    std::set<std::string> tr, va, te;
    for (size_t i : s.train) tr.insert(w[i].sequence);
    for (size_t i : s.val) va.insert(w[i].sequence);
    for (size_t i : s.test) te.insert(w[i].sequence);
    for (const auto& x : te) {
      CHECK(tr.count(x) == 0);
      CHECK(va.count(x) == 0);
    }
    for (const auto& x : va) CHECK(tr.count(x) == 0);
    CHECK(s.train.size() + s.val.size() + s.test.size() == w.size());
    CHECK(static_cast<double>(s.test.size()) >= 0.2 * static_cast<double>(w.size()));
    CHECK(!s.val.empty());
    CHECK(std::vector<std::string>(te.begin(), te.end()) == s.test_sequences);
    // Deterministic for a seed, different for another.
    CHECK(tt::SplitWindows(w, o).test == s.test);
    o.seed = 8;
    const tt::Split other = tt::SplitWindows(w, o);
    CHECK(other.train.size() + other.val.size() + other.test.size() == w.size());
  }

  TEST_CASE("a random split cuts the shuffled windows at the fractions") {
    tf::TracksFile f;
    f.tracks.push_back(Line("only", 1, 0, 50 * 100));
    const auto w = tt::CutWindows(f, 25, 50, 50);
    REQUIRE(w.size() == 100);
    tt::SplitOptions o;
    o.mode = tt::SplitMode::kRandom;
    const tt::Split s = tt::SplitWindows(w, o);
    CHECK(s.test.size() == 20);
    CHECK(s.val.size() == 12);  // round(0.15 * 80)
    CHECK(s.train.size() == 68);
    std::set<size_t> all(s.train.begin(), s.train.end());
    all.insert(s.val.begin(), s.val.end());
    all.insert(s.test.begin(), s.test.end());
    CHECK(all.size() == 100);
    // One sequence cannot be split by sequence.
    o.mode = tt::SplitMode::kSequence;
    CHECK_THROWS_WITH_AS(tt::SplitWindows(w, o), doctest::Contains("--split random"), std::runtime_error);
  }
}

TEST_SUITE("train.metrics") {
  TEST_CASE("metrics match a hand computation") {
    // Two windows, horizon 2; errors (dx, dy): w0: (3,4), (0,0); w1: (0,0), (6,8).
    tt::Matrix truth = tt::Matrix::Zero(2, 4);
    tt::Matrix pred(2, 4);
    pred << 3, 4, 0, 0, 0, 0, 6, 8;
    const tt::Metrics m = tt::ComputeMetrics(pred, truth, 1);
    // Squared errors: 9+16+0+0+0+0+36+64 = 125 over 8 coordinates.
    CHECK(m.mse == doctest::Approx(125.0 / 8));
    // Displacements 5, 0, 0, 10.
    CHECK(m.ade == doctest::Approx(15.0 / 4));
    CHECK(m.fde == doctest::Approx(5.0));  // (0 + 10) / 2
    REQUIRE(m.per_step_rmse.size() == 2);
    CHECK(m.per_step_rmse[0] == doctest::Approx(std::sqrt(25.0 / 4)));
    CHECK(m.per_step_rmse[1] == doctest::Approx(std::sqrt(100.0 / 4)));
    REQUIRE(m.block_mse.size() == 2);
    CHECK(m.block_mse[0] == doctest::Approx(25.0 / 4));
    CHECK(m.block_mse[1] == doctest::Approx(100.0 / 4));
    CHECK(m.median_displacement == doctest::Approx(2.5));  // sorted 0,0,5,10
    CHECK(m.p90_displacement == doctest::Approx(5 + 0.7 * 5));  // pos 2.7
    const tt::Metrics one = tt::ComputeMetrics(pred, truth, 2);
    REQUIRE(one.block_mse.size() == 1);
    CHECK(one.block_mse[0] == doctest::Approx(m.mse));
    CHECK_THROWS(tt::ComputeMetrics(pred, tt::Matrix::Zero(2, 2), 1));
  }
}
