// End-to-end bootstrap throughput (decode, detection once per window, MIL tracking, failure test)
// on a 1280x720 video, as frames per second, its ratio to real time (20 fps, the paper's rate)
// and to the straightforward pipeline measured in the same run: one thread, no read-ahead,
// MIL on the full-resolution frame with OpenCV's default parameters (also shown with OpenCV's
// own 2 threads, which is what the straightforward code gets without cv::setNumThreads(1)).
//
//   bench_bootstrap [--video V] [--detector SPEC] [--reps N] [--max-vehicles 3] [--classes a,b]
// Defaults: ../shared/data/videos/udacity_highway_a.mp4 with Yolo-Fastest-1.1-xl (2 vehicles per
// window on average); for 3 vehicles per window use a `trajcast synth` scene:
//   bench_bootstrap --video DIR/video.mp4 --detector labels:DIR/boxes.csv --classes car,van,truck Runs alternate
// (optimised, straightforward, ...) so that load from other processes hits both alike; the best
// run of each is reported, together with the CPU time.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "toolchain/bootstrap/bootstrap.h"
#include "toolchain/bootstrap/detector.h"

namespace {

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Figure {
  trajcast::bootstrap::MilParams mil;
  double fps = 0, cpu = 0, wall = 0, frames = 0;
  double vehicles_per_window = 0;
  double track_ms_per_frame = 0;
};

Figure RunOnce(const trajcast::bootstrap::BootstrapOptions& o, trajcast::bootstrap::Detector& det) {
  const double c0 = CpuSeconds();
  const auto r = trajcast::bootstrap::RunBootstrap(o, det);
  Figure f;
  f.mil = r.mil;
  f.cpu = CpuSeconds() - c0;
  f.wall = r.seconds_total;
  f.frames = static_cast<double>(r.frames);
  f.fps = f.frames / r.seconds_total;
  f.vehicles_per_window = r.windows > 0 ? static_cast<double>(r.tracks.size()) / r.windows : 0;
  f.track_ms_per_frame = 1000.0 * r.seconds_track / static_cast<double>(r.frames);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string data = std::string(TRAJCAST_SHARED_DATA_DIR);
  std::string video = data + "/videos/udacity_highway_a.mp4";
  std::string spec = "darknet:" + data + "/detectors/yolo-fastest-1.1/yolo-fastest-1.1-xl.cfg:" + data +
                     "/detectors/yolo-fastest-1.1/yolo-fastest-1.1-xl.weights";
  int reps = 2, max_vehicles = 3;
  std::string classes = "car,bus,truck";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--video")) video = argv[i + 1];
    else if (!std::strcmp(argv[i], "--detector")) spec = argv[i + 1];
    else if (!std::strcmp(argv[i], "--reps")) reps = std::max(1, std::atoi(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--max-vehicles")) max_vehicles = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--classes")) classes = argv[i + 1];
    else {
      std::fprintf(stderr, "bench_bootstrap: unknown flag %s\n", argv[i]);
      return 2;
    }
  }
  if (!std::filesystem::exists(video)) {
    std::printf("bench_bootstrap: skipped: %s is not on this machine\n", video.c_str());
    return 0;
  }
  try {
    auto det = trajcast::bootstrap::MakeDetector(trajcast::bootstrap::ParseDetectorSpec(spec), 0.2f);
    trajcast::bootstrap::BootstrapOptions fast;
    fast.video = video;
    fast.progress = false;
    fast.selection.max_vehicles = max_vehicles;
    fast.selection.classes.clear();
    for (size_t a = 0, b; a <= classes.size(); a = b + 1) {
      b = classes.find(',', a);
      if (b == std::string::npos) b = classes.size();
      if (b > a) fast.selection.classes.push_back(classes.substr(a, b - a));
    }
    trajcast::bootstrap::BootstrapOptions plain = fast;
    plain.threads = 1;
    plain.prefetch = false;
    plain.mil.track_scale = 1.0;  // full resolution, OpenCV's TrackerMIL::Params defaults
    plain.mil.search_radius = 25;
    plain.mil.num_features = 250;

    trajcast::bootstrap::BootstrapOptions plain_cv = plain;  // same, with OpenCV's 2 threads
    plain_cv.threads = 2;

    Figure best_fast, best_plain, best_plain_cv;
    for (int r = 0; r < reps; ++r) {
      const Figure a = RunOnce(fast, *det);
      const Figure b = RunOnce(plain, *det);
      const Figure c = RunOnce(plain_cv, *det);
      if (a.fps > best_fast.fps) best_fast = a;
      if (b.fps > best_plain.fps) best_plain = b;
      if (c.fps > best_plain_cv.fps) best_plain_cv = c;
    }
    std::printf("bench_bootstrap: %s, detector %s, %d rep(s), best of each\n", video.c_str(), det->Name().c_str(), reps);
    auto line = [](const char* name, const trajcast::bootstrap::BootstrapOptions& o, const Figure& f) {
      std::printf("  %-16s threads %d prefetch %d scale %.2f search %d features %d: %6.1f fps, %.2fx real time (20 "
                  "fps), track %.1f ms/frame, %.2f vehicles/window, cpu %.1f ms/frame, cpu/wall %.2f\n",
                  name, o.threads, o.prefetch ? 1 : 0, f.mil.track_scale, f.mil.search_radius, f.mil.num_features,
                  f.fps, f.fps / 20.0, f.track_ms_per_frame, f.vehicles_per_window, 1000.0 * f.cpu / f.frames,
                  f.cpu / f.wall);
    };
    line("optimised", fast, best_fast);
    line("straightforward", plain, best_plain);
    line("straightfwd+cv2", plain_cv, best_plain_cv);
    std::printf("  speed-up over the straightforward one-thread pipeline: %.2fx (over the same with OpenCV's 2 threads: "
                "%.2fx)\n", best_fast.fps / best_plain.fps, best_fast.fps / best_plain_cv.fps);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_bootstrap: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
