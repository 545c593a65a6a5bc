// The checks beside the KL test (toolchain/bootstrap/failure_checks.h) and the scoring fix: MIL's
// own losses are no true positive of any check.
#include <doctest/doctest.h>

#include <opencv2/core.hpp>

#include <stdexcept>
#include <string>
#include <vector>

#include "toolchain/bootstrap/failure_checks.h"
#include "toolchain/bootstrap/scoring.h"

namespace tb = trajcast::bootstrap;

namespace {

// A textured scene (vertical stripes of random grey) shifted left by `shift` pixels: the camera
// moves, so every background pixel changes between frames.
cv::Mat Scene(int shift, cv::Size size = {320, 180}) {
  cv::RNG rng(7);
  std::vector<uint8_t> col(static_cast<size_t>(size.width + 400));
  for (auto& c : col) c = static_cast<uint8_t>(rng.uniform(0, 256));
  cv::Mat m(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) m.at<uint8_t>(y, x) = col[static_cast<size_t>(x + shift)];
  }
  return m;
}

std::vector<cv::Rect2f> Boxes(cv::Rect2f start, float dx_per_frame, int n) {
  std::vector<cv::Rect2f> b;
  for (int i = 0; i < n; ++i) b.emplace_back(start.x + dx_per_frame * i, start.y, start.width, start.height);
  return b;
}

}  // namespace

TEST_SUITE("bootstrap.failure_checks") {
  TEST_CASE("--failure-checks parses names and refuses unknown, repeated or empty lists") {
    tb::FailureChecksParams p;
    tb::ParseFailureChecks("fb,kl", &p);
    CHECK(p.kl);
    CHECK(p.fb);
    CHECK_FALSE(p.redetect);
    CHECK_FALSE(p.still);
    CHECK(tb::FailureChecksText(p) == "kl,fb");
    CHECK_THROWS_WITH_AS(tb::ParseFailureChecks("kl,sift", &p), doctest::Contains("unknown check 'sift'"),
                         std::runtime_error);
    CHECK_THROWS_WITH_AS(tb::ParseFailureChecks("kl,kl", &p), doctest::Contains("twice"), std::runtime_error);
    CHECK_THROWS_AS(tb::ParseFailureChecks("", &p), std::runtime_error);
    p.redetect_iou = 1.5;
    CHECK_THROWS_WITH_AS(tb::CheckFailureChecksParams(p), doctest::Contains("--redetect-iou"), std::runtime_error);
  }

  TEST_CASE("redetect: a box the detector finds again passes, a box left where no vehicle is fails") {
    tb::FailureChecksParams p;
    std::vector<tb::Detection> dets(2);
    dets[0].box = {100, 50, 40, 30};
    dets[1].box = {200, 60, 50, 40};
    const tb::CheckResult on = tb::RedetectCheck({103, 51, 40, 30}, dets, p);
    CHECK(on.judged);
    CHECK_FALSE(on.failed);
    CHECK(on.value > 0.8);
    const tb::CheckResult off = tb::RedetectCheck({0, 60, 40, 30}, dets, p);  // stuck at the left edge
    CHECK(off.failed);
    CHECK(off.value == doctest::Approx(0));
    CHECK(tb::RedetectCheck({0, 60, 40, 30}, {}, p).failed);  // nothing detected at all
    // The vehicle has grown to twice the (fixed-size) MIL box, which still sits on it: IoU 0.25,
    // but each centre is inside the other box.
    std::vector<tb::Detection> grown(1);
    grown[0].box = {80, 40, 80, 60};
    const tb::CheckResult g = tb::RedetectCheck({100, 55, 40, 30}, grown, p);
    CHECK(g.value < p.redetect_iou);
    CHECK_FALSE(g.failed);
  }

  TEST_CASE("forward-backward: returning to the start box passes, ending elsewhere or lost fails") {
    tb::FailureChecksParams p;  // fb_frac 0.5 of the start width (40 px -> 20 px)
    const cv::Rect2f start(100, 50, 40, 30);
    CHECK_FALSE(tb::ForwardBackwardCheck(start, {104, 52, 40, 30}, false, p).failed);
    const tb::CheckResult away = tb::ForwardBackwardCheck(start, {130, 50, 40, 30}, false, p);
    CHECK(away.failed);
    CHECK(away.value == doctest::Approx(30));
    CHECK(tb::ForwardBackwardCheck(start, start, true, p).failed);
  }

  TEST_CASE("static: a stopped box at the image edge or on the moving background fails, a moving box and a "
            "lead car that keeps its place pass") {
    tb::FailureChecksParams p;  // 10 frames, 2 px, change >= 0.5 x scene, scene >= 4
    const int n = 51;
    const cv::Mat before = Scene(0), end = Scene(p.still_frames * 3);  // the camera pans 3 px a frame
    tb::StillDetail d;
    // Stuck at the left edge (the car has left the frame) on a uniform patch (a guardrail) that
    // does not change: only the edge rule can flag it.
    cv::Mat rail_before = before.clone(), rail_end = end.clone();
    rail_before(cv::Rect(0, 60, 50, 40)).setTo(120);
    rail_end(cv::Rect(0, 60, 50, 40)).setTo(120);
    const tb::CheckResult edge = tb::StillCheck(Boxes({0, 60, 50, 40}, 0, n), rail_before, rail_end, p, &d);
    CHECK(edge.judged);
    CHECK(d.at_edge);
    CHECK(d.box_change == doctest::Approx(0));
    CHECK(edge.failed);
    CHECK_FALSE(tb::StillCheck(Boxes({0, 60, 50, 40}, 3, n), rail_before, rail_end, p).failed);  // moving away
    // Stuck in the middle on the moving background: what it covers changes like the scene, flagged.
    const tb::CheckResult stuck = tb::StillCheck(Boxes({140, 60, 50, 40}, 0, n), before, end, p, &d);
    CHECK_FALSE(d.at_edge);
    CHECK(d.scene_change > p.still_scene);
    CHECK(d.box_change > p.still_change * d.scene_change);
    CHECK(stuck.failed);
    // The same box, but it follows a car that moves 3 px a frame: not stopped, passes.
    const tb::CheckResult moving = tb::StillCheck(Boxes({100, 60, 50, 40}, 3, n), before, end, p, &d);
    CHECK(d.motion_px == doctest::Approx(30));
    CHECK_FALSE(moving.failed);
    // A lead car at the ego speed: the box stays put and so do its pixels, while the scene moves.
    cv::Mat lead_before = before.clone(), lead_end = end.clone();
    const cv::Rect car(140, 60, 50, 40);
    lead_before(car).setTo(90);
    lead_end(car).setTo(90);
    const tb::CheckResult lead = tb::StillCheck(Boxes(car, 0, n), lead_before, lead_end, p, &d);
    CHECK(d.box_change == doctest::Approx(0));
    CHECK_FALSE(lead.failed);
    // A static scene (ego stopped): a stopped box in the middle is a parked car, not a failure.
    CHECK_FALSE(tb::StillCheck(Boxes({140, 60, 50, 40}, 0, n), before, before, p).failed);
    // Too short a track (MIL lost it early): not judged.
    CHECK_FALSE(tb::StillCheck(Boxes({0, 60, 50, 40}, 0, 5), before, end, p).judged);
  }

  TEST_CASE("scoring: a track MIL lost is flagged and truly failed, but no true positive of the KL test") {
    trajcast::formats::TracksFile truth;
    for (int id : {1, 2, 3}) {
      trajcast::formats::Track t;
      t.sequence = "s";
      t.track_id = id;
      for (int f = 0; f <= 4; ++f) t.observations.push_back({f, 100.f * id + f, 50, 40, 30, 1});
      truth.tracks.push_back(t);
    }
    tb::BootstrapResult r;
    r.checks.kl = true, r.checks.redetect = false, r.checks.fb = false, r.checks.still = false;
    auto track = [](int64_t id, float cx0, float drift, int n) {
      tb::BootTrack t;
      t.track_id = id;
      for (int f = 0; f < n; ++f) t.boxes.emplace_back(cx0 + f + drift * f - 20, 35.f, 40.f, 30.f);
      return t;
    };
    r.tracks.push_back(track(0, 100, 0, 5));  // on vehicle 1 throughout, KL says ok
    r.tracks.push_back(track(1, 200, 8, 5));  // drifts off vehicle 2, KL flags it
    r.tracks.push_back(track(2, 300, 0, 2));  // MIL lost vehicle 3 after two frames
    r.tracks[0].checks[tb::kCheckKl] = {true, false, -1};
    r.tracks[1].checks[tb::kCheckKl] = {true, true, 1};
    r.tracks[1].flagged = true;
    r.tracks[2].lost = true;
    r.tracks[2].flagged = true;           // the CSV flags a lost track ...
    r.tracks[2].verdict.failed = true;    // ... and its KL values (of a track with no end) would say failed
    const tb::Scores s = tb::ScoreAgainstTruth(r, truth, {}, {});
    CHECK(s.tracks[2].truly_failed);
    CHECK(s.tracks[2].why == "tracker lost");
    CHECK(s.lost == 1);
    // The KL test judged two tracks: one hit, one correct pass; the lost track is not among them.
    CHECK(s.tp == 1);
    CHECK(s.fp == 0);
    CHECK(s.fn == 0);
    CHECK(s.tn == 1);
    CHECK(s.checks[tb::kCheckKl].judged() == 2);
    CHECK(s.combined.judged() == 2);
    // The CSV flag over all tracks still counts it (what a user of the CSV gets).
    CHECK(s.flag.tp == 2);
    const nlohmann::json j = tb::ScoresToJson(s, {});
    CHECK(j["failure_test"]["tp"] == 1);
    CHECK(j["mil_lost"]["tracks"] == 1);
    CHECK(j["combinations"].contains("kl"));
  }
}
