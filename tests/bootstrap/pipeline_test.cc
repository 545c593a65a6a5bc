// The bootstrap end to end on tiny synthetic scenes written as frame directories (no codec
// needed), with the labels: detector, plus resampling, windows, selection, bad input and scoring.
#include <doctest/doctest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "formats/tracks_csv.h"
#include "tests/support/shared_data.h"
#include "toolchain/bootstrap/bootstrap.h"
#include "toolchain/bootstrap/frame_source.h"
#include "toolchain/bootstrap/scoring.h"

namespace tb = trajcast::bootstrap;
namespace fs = std::filesystem;

namespace {

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / "trajcast_bootstrap_pipeline_test" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct Mover {
  cv::Point start;
  cv::Size size;
  int vx_num, vy_num, den;  // integer motion: position = start + floor(v * frame / den)
  int jump_frame = -1;      // from this frame on the vehicle is displaced by `jump`
  cv::Point jump;
  cv::Scalar a, b;          // texture colour range
  cv::Rect At(int f) const {
    cv::Point p = start + cv::Point(vx_num * f / den, vy_num * f / den);
    if (jump_frame >= 0 && f >= jump_frame) p += jump;
    return {p, size};
  }
};

// A textured background and textured vehicles; labels.csv is the exact truth, also a valid
// tracks CSV (sequence, track_id, frame, cx, cy, w, h, score, class).
std::string WriteScene(const fs::path& dir, int frames, const std::vector<Mover>& movers, cv::Size size = {320, 240}) {
  cv::Mat bg(size, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(bg, cv::RNG::UNIFORM, cv::Scalar::all(40), cv::Scalar::all(140));
  cv::GaussianBlur(bg, bg, cv::Size(0, 0), 3);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) bg.at<cv::Vec3b>(y, x)[1] = cv::saturate_cast<uchar>(60 + y / 3);
  }
  const fs::path frames_dir = dir / "frames";
  fs::create_directories(frames_dir);
  std::string csv = "sequence,track_id,frame,cx,cy,w,h,score,class\n";
  for (int f = 0; f < frames; ++f) {
    cv::Mat img = bg.clone();
    for (size_t i = 0; i < movers.size(); ++i) {
      const Mover& m = movers[i];
      const cv::Rect r = m.At(f);
      cv::Mat patch(m.size, CV_8UC3);  // a fixed, non-periodic texture per vehicle
      cv::RNG prng(static_cast<uint64_t>(i) + 11);
      prng.fill(patch, cv::RNG::UNIFORM, m.a, m.b);
      cv::GaussianBlur(patch, patch, cv::Size(0, 0), 1.5);
      const int w = m.size.width, h = m.size.height;  // rear window, tail lights, plate
      cv::rectangle(patch, cv::Rect(w / 6, 3, 2 * w / 3, h / 3), cv::Scalar(25, 25, 25), cv::FILLED);
      cv::rectangle(patch, cv::Rect(2, h / 2, w / 6, h / 6), cv::Scalar(40, 40, 250), cv::FILLED);
      cv::rectangle(patch, cv::Rect(w - 2 - w / 6, h / 2, w / 6, h / 6), cv::Scalar(40, 40, 250), cv::FILLED);
      cv::rectangle(patch, cv::Rect(w / 2 - w / 8, 3 * h / 4, w / 4, h / 8), cv::Scalar(235, 235, 235), cv::FILLED);
      patch.copyTo(img(r));
      char line[160];
      std::snprintf(line, sizeof line, "tiny,%zu,%d,%.1f,%.1f,%d,%d,0.9,car\n", i + 1, f, r.x + r.width / 2.0,
                    r.y + r.height / 2.0, r.width, r.height);
      csv += line;
    }
    char name[32];
    std::snprintf(name, sizeof name, "f%03d.png", f);
    cv::imwrite((frames_dir / name).string(), img);
  }
  const std::string labels = (dir / "labels.csv").string();
  std::ofstream(labels) << csv;
  return labels;
}

std::vector<Mover> TwoCars() {
  return {Mover{{40, 120}, {64, 48}, 3, 1, 2, -1, {}, {0, 0, 120}, {90, 90, 255}},
          Mover{{200, 40}, {72, 52}, -2, 1, 2, -1, {}, {150, 60, 0}, {255, 200, 90}}};
}

tb::BootstrapOptions TinyOptions(const fs::path& dir) {
  tb::BootstrapOptions o;
  o.video = (dir / "frames").string();
  o.beta = 10;
  o.alpha = 5;
  o.failure.frames = 3;
  o.progress = false;
  return o;
}

}  // namespace

TEST_SUITE("bootstrap.pipeline") {
  TEST_CASE("automatic tracking scale and search radius follow the frame width") {
    tb::MilParams p;
    CHECK(tb::EffectiveMilParams(p, 1280).track_scale == doctest::Approx(1));  // the defaults are explicit
    CHECK(tb::EffectiveMilParams(p, 1280).search_radius == 8);
    p.track_scale = 0;
    p.search_radius = 0;
    CHECK(tb::EffectiveMilParams(p, 1280).track_scale == doctest::Approx(0.5));
    CHECK(tb::EffectiveMilParams(p, 1280).search_radius == 13);  // round(12.5)
    CHECK(tb::EffectiveMilParams(p, 640).track_scale == doctest::Approx(1));
    CHECK(tb::EffectiveMilParams(p, 320).search_radius == 25);
    p.track_scale = 0.25;
    CHECK(tb::EffectiveMilParams(p, 1280).search_radius == 6);  // round(6.25)
    p.search_radius = 9;
    CHECK(tb::EffectiveMilParams(p, 1280).search_radius == 9);
  }

  TEST_CASE("tracks do not depend on the number of OpenCV threads or on read-ahead") {
    const fs::path dir = FreshDir("determinism");
    const std::string labels = WriteScene(dir, 11, TwoCars());
    auto det = tb::MakeDetector(tb::ParseDetectorSpec("labels:" + labels), 0.2f);
    tb::BootstrapOptions o = TinyOptions(dir);
    o.threads = 1;
    o.prefetch = false;
    const auto a = trajcast::formats::FormatTracksCsv(tb::ToTracksFile(tb::RunBootstrap(o, *det)));
    o.threads = 2;
    o.prefetch = true;
    const auto b = trajcast::formats::FormatTracksCsv(tb::ToTracksFile(tb::RunBootstrap(o, *det)));
    CHECK(a == b);
  }

  TEST_CASE("windows start at k(beta+1) and only complete windows count") {
    CHECK(tb::WindowStarts(102, 50) == std::vector<int64_t>{0, 51});
    CHECK(tb::WindowStarts(101, 50) == std::vector<int64_t>{0});
    CHECK(tb::WindowStarts(50, 50).empty());
    CHECK(tb::WindowStarts(153, 50) == std::vector<int64_t>{0, 51, 102});
    CHECK(tb::WindowStarts(22, 10) == std::vector<int64_t>{0, 11});
  }

  TEST_CASE("selection keeps vehicle classes above the thresholds, largest boxes first, at most N") {
    tb::SelectionParams p;
    p.max_vehicles = 2;
    const std::vector<tb::Detection> d = {
        {{0, 0, 30, 20}, 0.9f, "car"},        // small
        {{100, 0, 60, 40}, 0.5f, "truck"},    // largest
        {{200, 0, 40, 40}, 0.95f, "bus"},     // second
        {{300, 0, 80, 80}, 0.9f, "person"},   // not a vehicle class
        {{400, 0, 90, 90}, 0.3f, "car"},      // below conf
        {{500, 0, 19, 40}, 0.9f, "car"},      // narrower than 20
        {{100, 0, 60, 40}, 0.45f, "car"},     // same vehicle as the truck: suppressed
    };
    auto s = tb::SelectVehicles(d, p);
    REQUIRE(s.size() == 2);
    CHECK(s[0].cls == "truck");
    CHECK(s[1].cls == "bus");
    p.max_vehicles = 5;
    s = tb::SelectVehicles(d, p);
    REQUIRE(s.size() == 3);
    CHECK(s[2].cls == "car");
    // Equal areas: the higher score first.
    s = tb::SelectVehicles({{{0, 0, 30, 30}, 0.5f, "car"}, {{100, 0, 30, 30}, 0.8f, "car"}}, p);
    CHECK(s[0].score == doctest::Approx(0.8));
  }

  TEST_CASE("resampling picks the source frame nearest in time and counts frames in the new rate") {
    CHECK(tb::SourceIndexForOutput(0, 30, 20) == 0);
    CHECK(tb::SourceIndexForOutput(1, 30, 20) == 2);  // 1.5 rounds up
    CHECK(tb::SourceIndexForOutput(2, 30, 20) == 3);
    CHECK(tb::SourceIndexForOutput(3, 25, 20) == 4);  // 3.75
    CHECK(tb::ResampledFrameCount(30, 30, 20) == 20);
    CHECK(tb::ResampledFrameCount(38, 25, 20) == 30);
    CHECK(tb::ResampledFrameCount(10, 10, 20) == 19);  // j = 19 -> 9.5 rounds to 10: out
    const fs::path dir = FreshDir("resample");
    for (int i = 0; i < 12; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "%03d.png", i);
      cv::imwrite((dir / name).string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(i * 10)));
    }
    tb::FrameSource src(dir.string(), 20, 30);
    CHECK(src.fps() == doctest::Approx(20));
    CHECK(src.estimated_frames() == tb::ResampledFrameCount(12, 30, 20));
    cv::Mat f;
    int64_t n = 0;
    while (src.Next(&f)) {
      CHECK(src.last_source_index() == tb::SourceIndexForOutput(n, 30, 20));
      CHECK(f.at<cv::Vec3b>(0, 0)[0] == 10 * tb::SourceIndexForOutput(n, 30, 20));
      ++n;
    }
    CHECK(n == tb::ResampledFrameCount(12, 30, 20));
  }

  TEST_CASE("the bootstrap of a tiny scene with the labels detector recovers the truth within 8 px") {
    const fs::path dir = FreshDir("tiny");
    const std::string labels = WriteScene(dir, 30, TwoCars());
    auto det = tb::MakeDetector(tb::ParseDetectorSpec("labels:" + labels), 0.2f);
    const auto truth = trajcast::formats::ReadTracksCsv(labels);
    for (double scale : {1.0, 0.5}) {
      CAPTURE(scale);
      tb::BootstrapOptions o = TinyOptions(dir);
      o.mil.track_scale = scale;  // the default radius 8 px, and 4 px on the half-size frame
      o.mil.search_radius = static_cast<int>(std::lround(8 * scale));
      const tb::BootstrapResult r = tb::RunBootstrap(o, *det);
      CHECK(r.windows == 2);              // frames 0..10 and 11..21; 22..29 are an incomplete window
      CHECK(r.dropped_tail_frames == 8);
      CHECK(r.warnings.size() == 1);
      REQUIRE(r.tracks.size() == 4);
      for (const auto& t : r.tracks) {
        CHECK(t.boxes.size() == 11u);
        CHECK_FALSE(t.verdict.failed);
      }
      CHECK(r.tracks[2].start_frame == 11);
      const tb::Scores s = tb::ScoreAgainstTruth(r, truth, {}, {});
      CHECK(s.matched == 4);
      // MIL lags a little behind a moving target; 8 px is an eighth of the smaller box's width.
      CHECK(s.mean_centre_error_px < 8.0);
      CHECK(s.tp + s.fp == 0);
      const auto file = tb::ToTracksFile(r);
      CHECK(file.tracks.size() == 4);
      CHECK(file.tracks[3].track_id == 4);  // window 1 x max_vehicles 3 + rank 1
      CHECK(file.tracks[0].sequence == "frames");
      // The CSV round-trips through the shared parser.
      const auto back = trajcast::formats::ParseTracksCsv(trajcast::formats::FormatTracksCsv(file), "out");
      CHECK(back.tracks.size() == 4);
      CHECK(back.has_kl);
    }
  }

  TEST_CASE("a vehicle that jumps away from the tracker is flagged as a failure, the other is not") {
    const fs::path dir = FreshDir("jump");
    std::vector<Mover> m = TwoCars();
    m[0].jump_frame = 4;
    m[0].jump = {130, -70};
    const std::string labels = WriteScene(dir, 11, m);
    auto det = tb::MakeDetector(tb::ParseDetectorSpec("labels:" + labels), 0.2f);
    const tb::BootstrapResult r = tb::RunBootstrap(TinyOptions(dir), *det);
    REQUIRE(r.tracks.size() == 2);
    const tb::BootTrack& jumped = r.tracks[0].boxes[0].width == 64 ? r.tracks[0] : r.tracks[1];
    const tb::BootTrack& steady = &jumped == &r.tracks[0] ? r.tracks[1] : r.tracks[0];
    CHECK(jumped.verdict.failed);
    CHECK(jumped.verdict.kl_positive > jumped.verdict.kl_negative);
    CHECK_FALSE(steady.verdict.failed);
    const tb::Scores s = tb::ScoreAgainstTruth(r, trajcast::formats::ReadTracksCsv(labels), {}, {});
    CHECK(s.tp == 1);
    CHECK(s.tn == 1);
    CHECK(s.precision == doctest::Approx(1));
    CHECK(s.recall == doctest::Approx(1));
  }

  TEST_CASE("review output has a contact sheet per track and a strip per window") {
    const fs::path dir = FreshDir("review");
    const std::string labels = WriteScene(dir, 11, TwoCars());
    auto det = tb::MakeDetector(tb::ParseDetectorSpec("labels:" + labels), 0.2f);
    tb::BootstrapOptions o = TinyOptions(dir);
    o.review_dir = (dir / "review").string();
    const tb::BootstrapResult r = tb::RunBootstrap(o, *det);
    REQUIRE(r.tracks.size() == 2);
    int images = 0;
    for (const auto& e : fs::directory_iterator(o.review_dir)) {
      CHECK(e.path().extension() == ".jpg");
      const cv::Mat img = cv::imread(e.path().string());
      CHECK_FALSE(img.empty());
      ++images;
    }
    CHECK(images == 3);
    const cv::Mat sheet = cv::imread((fs::path(o.review_dir) / "frames_w0_t0.jpg").string());
    CHECK(sheet.cols == 960);
  }

  TEST_CASE("a video shorter than one window gives no tracks, a warning and a header-only CSV") {
    const fs::path dir = FreshDir("short");
    const std::string labels = WriteScene(dir, 8, TwoCars());
    auto det = tb::MakeDetector(tb::ParseDetectorSpec("labels:" + labels), 0.2f);
    const tb::BootstrapResult r = tb::RunBootstrap(TinyOptions(dir), *det);
    CHECK(r.tracks.empty());
    CHECK(r.windows == 0);
    REQUIRE(r.warnings.size() == 1);
    CHECK(r.warnings[0].find("shorter than one window") != std::string::npos);
    CHECK(trajcast::formats::FormatTracksCsv(tb::ToTracksFile(r)) ==
          "sequence,track_id,frame,cx,cy,w,h,score,class,failed,kl_positive,kl_negative,lost\n");
  }

  TEST_CASE("the shared 38-frame clip is shorter than one 51-frame window") {
    TRAJCAST_REQUIRE_SHARED_DATA(video, "videos/udacity_highway_test.mp4");
    const fs::path dir = FreshDir("short_video");
    std::ofstream(dir / "none.csv") << "frame,cx,cy,w,h\n";
    auto det = tb::MakeDetector(tb::ParseDetectorSpec("labels:" + (dir / "none.csv").string()), 0.2f);
    tb::BootstrapOptions o;
    o.video = video;
    o.progress = false;
    const tb::BootstrapResult r = tb::RunBootstrap(o, *det);
    CHECK(r.frames == 38);
    CHECK(r.tracks.empty());
    CHECK(r.dropped_tail_frames == 38);
    CHECK(r.sequence == "udacity_highway_test");
  }

  TEST_CASE("a window without detections is a warning, not an error") {
    const fs::path dir = FreshDir("nodet");
    WriteScene(dir, 11, TwoCars());
    std::ofstream(dir / "none.csv") << "frame,cx,cy,w,h\n";
    auto det = tb::MakeDetector(tb::ParseDetectorSpec("labels:" + (dir / "none.csv").string()), 0.2f);
    const tb::BootstrapResult r = tb::RunBootstrap(TinyOptions(dir), *det);
    CHECK(r.windows == 1);
    CHECK(r.windows_without_vehicles == 1);
    REQUIRE(r.warnings.size() == 1);
    CHECK(r.warnings[0].find("no vehicle detected") != std::string::npos);
  }

  TEST_CASE("missing, undecodable and empty inputs fail with a message naming them") {
    const fs::path dir = FreshDir("bad");
    std::ofstream(dir / "none.csv") << "frame,cx,cy,w,h\n";
    auto det = tb::MakeDetector(tb::ParseDetectorSpec("labels:" + (dir / "none.csv").string()), 0.2f);
    tb::BootstrapOptions o;
    o.progress = false;
    auto error = [&](const std::string& video) {
      o.video = video;
      try {
        tb::RunBootstrap(o, *det);
      } catch (const std::runtime_error& e) {
        return std::string(e.what());
      }
      return std::string();
    };
    CHECK(error((dir / "missing.mp4").string()).find("does not exist") != std::string::npos);
    std::ofstream(dir / "garbage.mp4") << "this is not a video at all";
    const std::string garbage = error((dir / "garbage.mp4").string());
    CHECK(garbage.find("garbage.mp4") != std::string::npos);
    fs::create_directories(dir / "empty_dir");
    CHECK(error((dir / "empty_dir").string()).find("no .png") != std::string::npos);
    o.beta = 1;
    CHECK(error((dir / "empty_dir").string()).find("--beta") != std::string::npos);
  }

  TEST_CASE("scoring matches by IoU at the detection frame and names true failures") {
    trajcast::formats::TracksFile truth;
    for (int id : {1, 2}) {
      trajcast::formats::Track t;
      t.sequence = "s";
      t.track_id = id;
      for (int f = 0; f <= 4; ++f) t.observations.push_back({f, 100.f * id + f, 50, 40, 30, 1});
      truth.tracks.push_back(t);
    }
    tb::BootstrapResult r;
    auto track = [](int64_t id, float cx0, float drift) {
      tb::BootTrack t;
      t.track_id = id;
      for (int f = 0; f <= 4; ++f) t.boxes.emplace_back(cx0 + f + drift * f - 20, 35.f, 40.f, 30.f);
      return t;
    };
    r.tracks.push_back(track(0, 100, 0));    // on vehicle 1 throughout
    r.tracks.push_back(track(1, 200, 8));    // drifts 32 px off vehicle 2 by the end (> 0.5 x 40)
    r.tracks.push_back(track(2, 600, 0));    // nothing there
    r.checks.redetect = r.checks.still = false;  // the KL test alone
    for (auto& t : r.tracks) t.checks[tb::kCheckKl].judged = true;
    r.tracks[1].checks[tb::kCheckKl].failed = true;
    r.tracks[0].checks[tb::kCheckKl].failed = true;  // a false alarm
    const tb::Scores s = tb::ScoreAgainstTruth(r, truth, {}, {});
    CHECK(s.tracks[0].truth_id == 1);
    CHECK(s.tracks[0].mean_error_px == doctest::Approx(0));
    CHECK_FALSE(s.tracks[0].truly_failed);
    CHECK(s.tracks[1].truth_id == 2);
    CHECK(s.tracks[1].end_error_px == doctest::Approx(32));
    CHECK(s.tracks[1].truly_failed);
    CHECK(s.tracks[2].truth_id == -1);
    CHECK(s.tracks[2].truly_failed);
    CHECK(s.matched == 2);
    CHECK(s.mean_centre_error_px == doctest::Approx((0 + 8 + 16 + 24 + 32) / 10.0));
    CHECK(s.tp == 1);
    CHECK(s.fp == 1);
    CHECK(s.fn == 1);
    CHECK(s.precision == doctest::Approx(0.5));
    CHECK(s.recall == doctest::Approx(0.5));
    // The opposite carriageway makes vehicle 1's track a true failure too.
    const tb::Scores o = tb::ScoreAgainstTruth(r, truth, {1}, {});
    CHECK(o.tracks[0].truly_failed);
    CHECK(o.tracks[0].why == "opposite carriageway");
  }
}
