// The synthetic scene: determinism, geometry of the truth boxes, the oncoming vehicle, the
// boxes.csv subset rule, occlusion, lighting, and writing a scene directory.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "toolchain/synth/synth.h"
#include "toolchain/synth/synth_internal.h"

namespace fs = std::filesystem;
using trajcast::formats::FormatTracksCsv;
using trajcast::synth::Scene;
using trajcast::synth::SceneOptions;

namespace {

SceneOptions Small(uint64_t seed) {
  SceneOptions o;
  o.seed = seed;
  o.frames = 60;
  o.width = 320;
  o.height = 180;
  o.vehicles = 8;
  return o;
}

// The default demo scene (1280x720, 408 frames), built once for the test of its contents.
const Scene& Default() {
  static const Scene scene{SceneOptions{}};
  return scene;
}

// Its first 120 frames, at full size (boxes large enough to compare geometry).
SceneOptions MediumOptions() {
  SceneOptions o;
  o.frames = 120;
  return o;
}
const Scene& Medium() {
  static const Scene scene{MediumOptions()};
  return scene;
}

std::string TempDir(const std::string& tag) {
  const fs::path p = fs::temp_directory_path() / ("trajcast_synth_test_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p.string();
}

}  // namespace

TEST_SUITE("synth.scene") {
  TEST_CASE("the same seed gives identical truth, boxes, scene.json and pixels") {
    const Scene a(Small(7)), b(Small(7));
    CHECK(FormatTracksCsv(a.Truth()) == FormatTracksCsv(b.Truth()));
    CHECK(FormatTracksCsv(a.Boxes()) == FormatTracksCsv(b.Boxes()));
    CHECK(a.SceneJson("video.mp4") == b.SceneJson("video.mp4"));
    for (int f : {0, 31, 59}) {
      cv::Mat fa, fb;
      a.Render(f, fa);
      b.Render(f, fb);
      REQUIRE(fa.size() == cv::Size(320, 180));
      CHECK(cv::norm(fa, fb, cv::NORM_INF) == 0);
    }
  }

  TEST_CASE("a different seed gives a different scene") {
    const Scene a(Small(7)), b(Small(8));
    CHECK(FormatTracksCsv(a.Truth()) != FormatTracksCsv(b.Truth()));
    cv::Mat fa, fb;
    a.Render(10, fa);
    b.Render(10, fb);
    CHECK(cv::norm(fa, fb, cv::NORM_L1) > 0);
  }

  TEST_CASE("truth boxes lie inside the frame and every vehicle is seen") {
    const SceneOptions o = Small(3);
    const Scene s(o);
    const auto truth = s.Truth();
    CHECK(truth.has_class);
    CHECK(truth.has_failed);
    CHECK(truth.tracks.size() == s.vehicles().size());
    size_t rows = 0;
    for (const auto& t : truth.tracks) {
      CHECK(t.sequence == "synth_seed3");
      CHECK_FALSE(t.failed);
      CHECK((t.cls == "car" || t.cls == "van" || t.cls == "truck"));
      for (const auto& ob : t.observations) {
        ++rows;
        CHECK(ob.w >= 2.0f);
        CHECK(ob.h >= 2.0f);
        CHECK(ob.cx - ob.w / 2 >= -1e-3f);
        CHECK(ob.cy - ob.h / 2 >= -1e-3f);
        CHECK(ob.cx + ob.w / 2 <= static_cast<float>(o.width) + 1e-3f);
        CHECK(ob.cy + ob.h / 2 <= static_cast<float>(o.height) + 1e-3f);
        CHECK(ob.frame >= 0);
        CHECK(ob.frame < o.frames);
      }
    }
    CHECK(rows > 100);
  }

  TEST_CASE("a vehicle farther away is smaller and higher in the image") {
    const Scene& s = Medium();
    const auto& vehicles = s.vehicles();
    int compared = 0;
    for (int f = 0; f < s.num_frames(); f += 17) {
      for (size_t i = 0; i < vehicles.size(); ++i) {
        for (size_t j = 0; j < vehicles.size(); ++j) {
          const auto& a = s.annotation(f, i);
          const auto& b = s.annotation(f, j);
          if (!a.visible || !b.visible || a.in_frame_fraction < 1 || b.in_frame_fraction < 1) continue;
          if (b.depth_m < a.depth_m + 20) continue;  // b clearly farther than a
          ++compared;
          // On a flat road the ground contact (box bottom) of the farther one is higher.
          CHECK(b.cy + b.h / 2 < a.cy + a.h / 2);
          if (vehicles[i].cls == vehicles[j].cls && b.depth_m > 1.3 * a.depth_m) CHECK(b.h < a.h);
        }
      }
    }
    CHECK(compared > 20);
  }

  TEST_CASE("truth boxes match the projected geometry of the camera") {
    // The box bottom is where the vehicle touches the road: the flat-ground distance of that image
    // row lies between the vehicle's rear and its rear axle (same direction) or front and front axle.
    using namespace trajcast::synth;
    const SceneOptions o = MediumOptions();
    const Scene& s = Medium();
    const ScenePlan plan = PlanScene(o);
    int checked = 0;
    for (int f = 0; f < o.frames; f += 25) {
      const FrameState& fs = plan.frames[static_cast<size_t>(f)];
      for (size_t i = 0; i < plan.vehicles.size(); ++i) {
        const auto& a = s.annotation(f, i);
        if (!a.visible || a.in_frame_fraction < 1 || a.depth_m > 120) continue;
        const VehiclePlan& v = plan.vehicles[i];
        const Pose pose = VehiclePose(fs, v, plan.s_ego0);
        const double end = v.info.opposite ? v.info.length_m / 2 : -v.info.length_m / 2;
        const double near_end = VehicleToCamera(fs, pose, 0, end, 0).z;
        const double ground = GroundDistanceOfRow(plan.camera, fs, a.cy + a.h / 2);
        CHECK(ground >= near_end - 1.0);
        CHECK(ground <= near_end + 3.0);
        // The centre of the box is near the projection of the vehicle's centre.
        const cv::Point2d c = Project(plan.camera, VehicleToCamera(fs, pose, 0, 0, v.info.height_m / 2));
        CHECK(std::abs(c.x - a.cx) < a.w / 2);
        ++checked;
      }
    }
    CHECK(checked > 10);
  }

  TEST_CASE("an oncoming vehicle on the opposite carriageway approaches and leaves the frame") {
    const Scene s(Small(5));
    const auto& vehicles = s.vehicles();
    int oncoming = 0, growing_pairs = 0, leaving = 0;
    for (size_t i = 0; i < vehicles.size(); ++i) {
      if (!vehicles[i].opposite) continue;
      ++oncoming;
      CHECK(vehicles[i].start_lane.rfind("opposite", 0) == 0);
      // Closing at both speeds (~50 m/s): over the 3 s scene its depth falls by far more than 60 m.
      CHECK(s.annotation(s.num_frames() - 1, i).depth_m < s.annotation(0, i).depth_m - 60);
      int last_clear = -1;
      for (int f = 0; f < s.num_frames(); ++f) {
        const auto& a = s.annotation(f, i);
        if (a.visible && a.in_frame_fraction < 1 && a.depth_m > 0) ++leaving;
        if (!a.visible || a.in_frame_fraction < 1 || a.occluded_fraction > 0.05f) continue;
        if (last_clear >= 0) {
          const auto& p = s.annotation(last_clear, i);
          CHECK(a.h >= p.h);    // it grows as it approaches
          CHECK(a.cx <= p.cx);  // and drifts to the left edge (left-hand carriageway)
          ++growing_pairs;
        }
        last_clear = f;
      }
    }
    CHECK(oncoming >= 2);  // 8 vehicles: a quarter oncoming
    CHECK(growing_pairs >= 3);
    CHECK(leaving >= 1);
    CHECK(s.SceneJson("video.mp4").find("\"failure_candidates\": [\n    7,\n    8\n  ]") != std::string::npos);
  }

  TEST_CASE("boxes.csv is the visible, not heavily occluded subset of the truth") {
    const SceneOptions o = Small(11);
    const Scene s(o);
    const auto truth = s.Truth();
    const auto boxes = s.Boxes();
    CHECK(boxes.has_score);
    CHECK(boxes.has_class);
    CHECK_FALSE(boxes.has_failed);
    std::map<std::pair<int64_t, int64_t>, trajcast::formats::Observation> truth_rows;
    for (const auto& t : truth.tracks) {
      for (const auto& ob : t.observations) truth_rows[{t.track_id, ob.frame}] = ob;
    }
    size_t n = 0;
    std::set<std::pair<int64_t, int64_t>> in_boxes;
    for (const auto& t : boxes.tracks) {
      for (const auto& ob : t.observations) {
        ++n;
        const auto it = truth_rows.find({t.track_id, ob.frame});
        REQUIRE(it != truth_rows.end());
        CHECK(it->second.cx == ob.cx);
        CHECK(it->second.w == ob.w);
        CHECK(ob.score > 0.5f);
        CHECK(ob.score <= 1.0f);
        in_boxes.insert({t.track_id, ob.frame});
      }
    }
    CHECK(n > 0);
    CHECK(n < truth_rows.size());
    // The rule, row by row, from the annotations.
    for (size_t i = 0; i < s.vehicles().size(); ++i) {
      for (int f = 0; f < o.frames; ++f) {
        const auto& a = s.annotation(f, i);
        const bool rule = a.visible && a.w >= static_cast<float>(o.width) / 80.0f && a.h >= static_cast<float>(o.height) / 80.0f && a.in_frame_fraction >= 0.6f &&
                          a.occluded_fraction <= 0.3f;
        CHECK(rule == (in_boxes.count({s.vehicles()[i].track_id, f}) == 1));
      }
    }
  }

  TEST_CASE("nearer vehicles occlude farther ones, and occluded frames are reported") {
    const Scene& s = Medium();
    double max_occluded = 0;
    for (size_t i = 0; i < s.vehicles().size(); ++i) {
      for (int f = 0; f < s.num_frames(); ++f) {
        const auto& a = s.annotation(f, i);
        if (a.visible && a.w * a.h >= 400) max_occluded = std::max(max_occluded, static_cast<double>(a.occluded_fraction));
      }
    }
    CHECK(max_occluded > 0.3);
    const std::string json = s.SceneJson("video.mp4");
    CHECK(json.find("\"occluded_frames\": [\n        [") != std::string::npos);
  }

  TEST_CASE("the default scene has lane changes, an overtaking and several windows") {
    const Scene& s = Default();
    CHECK(s.num_frames() == 408);
    int lane_changes = 0, opposite = 0;
    for (const auto& v : s.vehicles()) {
      lane_changes += static_cast<int>(v.lane_changes.size());
      opposite += v.opposite ? 1 : 0;
    }
    CHECK(lane_changes >= 1);
    CHECK(opposite == 2);
    CHECK(s.vehicles().size() == 8);
    // Overtaking: some same-direction vehicle is ahead of the camera at one time and beside or behind
    // it later (its depth changes sign), or the reverse.
    bool overtaking = false;
    for (size_t i = 0; i < s.vehicles().size(); ++i) {
      if (s.vehicles()[i].opposite) continue;
      const double d0 = s.annotation(0, i).depth_m, d1 = s.annotation(s.num_frames() - 1, i).depth_m;
      overtaking = overtaking || (d0 > 5 && d1 < 0) || (d0 < 0 && d1 > 5);
    }
    CHECK(overtaking);
  }

  TEST_CASE("the cloud shadow dims the frame and the light comes back") {
    const Scene s(Small(2));
    double lowest = 1;
    int darkest = 0;
    for (int f = 0; f < s.num_frames(); ++f) {
      if (s.lighting_gain(f) < lowest) {
        lowest = s.lighting_gain(f);
        darkest = f;
      }
    }
    CHECK(lowest < 0.7);
    CHECK(s.lighting_gain(0) == 1.0);
    CHECK(s.lighting_gain(s.num_frames() - 1) == 1.0);
    cv::Mat bright, dark;
    s.Render(0, bright);
    s.Render(darkest, dark);
    CHECK(cv::mean(dark)[1] < 0.8 * cv::mean(bright)[1]);
  }

  TEST_CASE("bad options are rejected with a message naming them") {
    SceneOptions o = Small(1);
    o.vehicles = 1;
    CHECK_THROWS_WITH_AS(Scene{o}, doctest::Contains("--vehicles"), std::runtime_error);
    o = Small(1);
    o.frames = 1;
    CHECK_THROWS_WITH_AS(Scene{o}, doctest::Contains("--frames"), std::runtime_error);
    o = Small(1);
    o.sequence = "a,b";
    CHECK_THROWS_AS(Scene{o}, std::runtime_error);
  }
}

TEST_SUITE("synth.write") {
  TEST_CASE("a scene directory holds the video, truth, boxes and scene.json, and is replaced whole") {
    const std::string dir = TempDir("write");
    SceneOptions o = Small(4);
    o.frames = 12;
    const Scene s(o);
    int calls = 0;
    trajcast::synth::WriteOptions w;
    w.progress = [&](int done, int total) {
      ++calls;
      CHECK(total == 12);
      CHECK(done == calls);
    };
    const auto r = trajcast::synth::WriteScene(s, dir, w);
    CHECK(calls == 12);
    CHECK(fs::exists(fs::path(dir) / "truth.csv"));
    CHECK(fs::exists(fs::path(dir) / "boxes.csv"));
    CHECK(fs::exists(fs::path(dir) / "scene.json"));
    if (r.used_frames_fallback) {
      CHECK(fs::exists(fs::path(dir) / "frames" / "000011.png"));
    } else {
      cv::VideoCapture cap((fs::path(dir) / "video.mp4").string());
      REQUIRE(cap.isOpened());
      int n = 0;
      cv::Mat frame;
      while (cap.read(frame)) {
        CHECK(frame.size() == cv::Size(320, 180));
        ++n;
      }
      CHECK(n == 12);
    }
    const auto truth = trajcast::formats::ReadTracksCsv((fs::path(dir) / "truth.csv").string());
    CHECK(FormatTracksCsv(truth) == FormatTracksCsv(s.Truth()));
    // Writing another scene into the same directory replaces the files; no staging is left.
    o.seed = 5;
    const Scene s2(o);
    trajcast::synth::WriteScene(s2, dir);
    const auto truth2 = trajcast::formats::ReadTracksCsv((fs::path(dir) / "truth.csv").string());
    CHECK(FormatTracksCsv(truth2) == FormatTracksCsv(s2.Truth()));
    for (const auto& e : fs::directory_iterator(dir)) CHECK(e.path().filename().string().rfind(".synth-staging", 0) != 0);
    // PNG frames instead of the video: the frames decode to the rendered pixels, the video is gone.
    trajcast::synth::WriteOptions png;
    png.png_frames = true;
    const auto rp = trajcast::synth::WriteScene(s2, dir, png);
    CHECK(rp.used_frames_fallback);
    CHECK(rp.video == "frames/%06d.png");
    CHECK_FALSE(fs::exists(fs::path(dir) / "video.mp4"));
    const cv::Mat f7 = cv::imread((fs::path(dir) / "frames" / "000007.png").string());
    cv::Mat r7;
    s2.Render(7, r7);
    REQUIRE(f7.size() == r7.size());
    CHECK(cv::norm(f7, r7, cv::NORM_INF) == 0);
    CHECK_FALSE(fs::exists(fs::path(dir) / "frames" / "000012.png"));
    CHECK(trajcast::formats::ReadFileBytes((fs::path(dir) / "scene.json").string()).size() > 100);
    fs::remove_all(dir);
  }

  TEST_CASE("an unwritable output directory is an error naming it, and nothing is left") {
    const std::string dir = TempDir("blocked");
    trajcast::formats::WriteFileAtomically(dir, std::string("a file, not a directory"));
    SceneOptions o = Small(4);
    o.frames = 3;
    const Scene s(o);
    CHECK_THROWS_WITH_AS(trajcast::synth::WriteScene(s, dir), doctest::Contains(dir.c_str()), std::runtime_error);
    fs::remove_all(dir);
  }
}
