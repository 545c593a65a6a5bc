// trajcast_synth: a deterministic, dashcam-like synthetic driving scene with exact ground truth,
// for exercising `trajcast bootstrap` (detection, MIL tracking, the failure test) end to end.
//
// The scene: a divided highway in perspective (3 lanes our way, a grass median, 2 lanes the other
// way), seen by a pinhole camera 1.4 m above the road in the centre lane of an ego car that drives
// at ~25 m/s, wanders slightly in its lane and follows a gently curving road. Vehicles (car, van,
// truck: cuboid bodies with rear window, tail lights, plate, bumper, wheels, shadow) move in road
// coordinates: a lead car that changes lane and uncovers a truck it was occluding, a car that the
// ego overtakes, a car that overtakes the ego, far traffic, and one or more vehicles on the
// opposite carriageway that approach fast (the known MIL tracking failures). A cloud shadow dims the
// whole frame for a while (global brightness ramp). Mild Gaussian sensor noise, blur and vignette.
//
// Determinism: everything derives from SceneOptions (the seed through SplitMix64 and fixed
// formulas; no std:: distributions), so the same options give the same truth, boxes and pixels on
// the same build.
//
// Image coordinates: pixels, origin top-left, x right, y down; a box is centre and size, clipped to
// the frame. Road coordinates: s along the road (m, ego direction), d across it (m, right positive,
// 0 = centre of the ego's lane).
#ifndef TRAJCAST_TOOLCHAIN_SYNTH_SYNTH_H_
#define TRAJCAST_TOOLCHAIN_SYNTH_SYNTH_H_

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "formats/tracks_csv.h"

// Only Scene::Render takes an OpenCV type; a declaration keeps OpenCV out of this header (and so
// out of the CLI), the definition is in render.cc.
namespace cv {
class Mat;
}

namespace trajcast::synth {

struct SceneOptions {
  uint64_t seed = 1;
  int frames = 408;    // 8 windows of 51 frames (windows start at k * (beta + 1), beta = 50)
  int vehicles = 8;    // in all; max(1, vehicles / 4) of them on the opposite carriageway
  int width = 1280;
  int height = 720;
  double fps = 20.0;
  std::string sequence;  // the tracks CSV `sequence`; empty: "synth_seed<seed>"
};

// Throws std::runtime_error naming the bad option (frames >= 2, vehicles in 2..40, width and
// height in 64..4096, fps in 1..240).
void ValidateOptions(const SceneOptions& options);

enum class VehicleClass { kCar, kVan, kTruck };
const char* ClassName(VehicleClass cls);  // "car", "van", "truck"

// Lane names: same carriageway "left", "centre", "right"; opposite "opposite_inner" (next to the
// median) and "opposite_outer".
struct LaneChange {
  int start_frame = 0, end_frame = 0;  // the lateral move spans these frames (clamped to the scene)
  std::string from_lane, to_lane;
};

struct VehicleInfo {
  int64_t track_id = 0;  // 1-based, the tracks CSV track_id
  VehicleClass cls = VehicleClass::kCar;
  std::string role;      // e.g. "lead_lane_change", "overtaken", "opposite"
  bool opposite = false;  // on the opposite carriageway: a known tracking-failure candidate
  int key_frame = -1;     // oncoming only: frame at which it is 45-75 m ahead (a window start, 51k)
  std::string start_lane;
  std::vector<LaneChange> lane_changes;
  double length_m = 0, width_m = 0, height_m = 0;
  double mean_speed_mps = 0;           // over the scene, along its own direction of travel
  std::array<int, 3> colour_bgr{};     // body colour
};

// One vehicle in one frame (an annotation; all image quantities in pixels).
struct VehicleFrame {
  bool visible = false;     // a truth.csv row: box at least 2x2 px in the frame, not fully hidden
  bool detectable = false;  // a boxes.csv row (see Scene::Boxes)
  float cx = 0, cy = 0, w = 0, h = 0;  // amodal silhouette box, clipped to the frame
  float depth_m = 0;                   // camera-space depth of the vehicle's centre
  float in_frame_fraction = 0;  // share of the silhouette's area inside the frame
  float occluded_fraction = 0;  // share of its in-frame pixels hidden by nearer vehicles or the hood
  float score = 0;              // synthetic detector confidence for boxes.csv
};

class Scene {
 public:
  // Plans the kinematics and annotates every frame (no pixels rendered yet). Throws on bad options.
  explicit Scene(const SceneOptions& options);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  const SceneOptions& options() const;
  const std::string& sequence() const;
  int num_frames() const;
  const std::vector<VehicleInfo>& vehicles() const;
  // frame in [0, num_frames()), vehicle index in [0, vehicles().size()).
  const VehicleFrame& annotation(int frame, size_t vehicle) const;
  // Global brightness gain of the frame (1 = full daylight; the cloud shadow dips below).
  double lighting_gain(int frame) const;

  // Renders frame `frame` into `bgr` (allocated as CV_8UC3, height x width). Deterministic.
  void Render(int frame, cv::Mat& bgr) const;

  // truth.csv: every visible frame of every vehicle; columns class and failed (always 0).
  formats::TracksFile Truth() const;
  // boxes.csv: the detectable subset of the truth rows, with score and class: box at least
  // width/80 x height/80 px, at least 60 % of the silhouette inside the frame, at most 30 % of its
  // in-frame pixels hidden by nearer vehicles or the hood.
  formats::TracksFile Boxes() const;
  // scene.json (see WriteScene); `video` is the entry written for the frames ("video.mp4" or
  // "frames/%06d.png").
  std::string SceneJson(const std::string& video) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

struct WriteResult {
  std::string video;  // "video.mp4" or "frames/%06d.png", relative to the directory
  bool used_frames_fallback = false;
  size_t truth_rows = 0, box_rows = 0;
};

struct WriteOptions {
  bool png_frames = false;                    // write frames/%06d.png even if mp4v is available
  std::function<void(int, int)> progress;     // called with (frames done, total) after each frame
};

// Renders the scene into `dir` (created if missing): video.mp4 (cv::VideoWriter, fourcc mp4v; if
// it cannot be opened, or options.png_frames, frames/000000.png ... instead), truth.csv, boxes.csv,
// scene.json. All files are written into a hidden staging directory inside `dir` and renamed into
// place only after every one is complete; a failure leaves `dir`'s previous files as they were.
// The other form of frames from an earlier run (video.mp4 or frames/) is removed.
WriteResult WriteScene(const Scene& scene, const std::string& dir, const WriteOptions& options = {});

}  // namespace trajcast::synth

#endif  // TRAJCAST_TOOLCHAIN_SYNTH_SYNTH_H_
