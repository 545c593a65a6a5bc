// Scene: the plan plus per-frame annotations (truth and detectable boxes, occlusion), the tracks
// CSVs, scene.json, and writing a scene directory.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "formats/atomic_file.h"
#include "toolchain/synth/synth_internal.h"

namespace trajcast::synth {
namespace fs = std::filesystem;

struct Scene::Impl {
  ScenePlan plan;
  std::vector<VehicleFrame> annotations;  // frame-major: [frame * num_vehicles + vehicle]
  std::vector<VehicleInfo> infos;
};

namespace {

constexpr int kShift = 4;

std::vector<cv::Point> ToFixed(const std::vector<cv::Point2d>& poly, double ox, double oy, double scale) {
  std::vector<cv::Point> out;
  for (const auto& p : poly) {
    out.emplace_back(static_cast<int>(std::lround((p.x - ox) * scale * 16.0)),
                     static_cast<int>(std::lround((p.y - oy) * scale * 16.0)));
  }
  return out;
}

// Silhouette pixels of one vehicle: in all, and inside the frame (the vehicle alone).
void SilhouetteArea(const std::vector<ProjectedPart>& parts, const cv::Rect2d& box, int width, int height,
                    double* total, double* in_frame) {
  const int x0 = static_cast<int>(std::floor(box.x)) - 1, y0 = static_cast<int>(std::floor(box.y)) - 1;
  const int x1 = static_cast<int>(std::ceil(box.x + box.width)) + 1, y1 = static_cast<int>(std::ceil(box.y + box.height)) + 1;
  const cv::Rect frame(0, 0, width, height);
  const cv::Rect all(x0, y0, x1 - x0, y1 - y0);
  auto draw = [&](cv::Mat& mask, double ox, double oy, double scale) {
    for (const ProjectedPart& pp : parts) {
      if (pp.hull.size() >= 3) cv::fillConvexPoly(mask, ToFixed(pp.hull, ox, oy, scale), cv::Scalar(255), cv::LINE_8, kShift);
    }
  };
  const cv::Rect inside = all & frame;
  if (all.width <= 2048 && all.height <= 2048) {
    cv::Mat mask(all.size(), CV_8UC1, cv::Scalar(0));
    draw(mask, all.x, all.y, 1.0);
    *total = cv::countNonZero(mask);
    *in_frame = inside.area() > 0 ? cv::countNonZero(mask(inside - all.tl())) : 0;
    return;
  }
  const double scale = 1024.0 / std::max(all.width, all.height);
  cv::Mat small(static_cast<int>(std::ceil(all.height * scale)) + 1, static_cast<int>(std::ceil(all.width * scale)) + 1,
                CV_8UC1, cv::Scalar(0));
  draw(small, all.x, all.y, scale);
  *total = cv::countNonZero(small) / (scale * scale);
  *in_frame = 0;
  if (inside.area() > 0) {
    cv::Mat mask(inside.size(), CV_8UC1, cv::Scalar(0));
    draw(mask, inside.x, inside.y, 1.0);
    *in_frame = cv::countNonZero(mask);
  }
}

void Annotate(Scene::Impl& impl) {
  const ScenePlan& plan = impl.plan;
  const Camera& cam = plan.camera;
  const size_t nv = plan.vehicles.size();
  const int nf = plan.options.frames;
  impl.annotations.assign(static_cast<size_t>(nf) * nv, VehicleFrame{});
  const double min_w = cam.width / 80.0, min_h = cam.height / 80.0;
  cv::Mat id;
  std::vector<int64_t> pixels(256);
  for (int f = 0; f < nf; ++f) {
    RenderFrame(plan, f, nullptr, &id);
    std::fill(pixels.begin(), pixels.end(), 0);
    for (int y = 0; y < id.rows; ++y) {
      const uint8_t* row = id.ptr<uint8_t>(y);
      for (int x = 0; x < id.cols; ++x) ++pixels[row[x]];
    }
    const FrameState& fs = plan.frames[static_cast<size_t>(f)];
    for (size_t i = 0; i < nv; ++i) {
      VehicleFrame& a = impl.annotations[static_cast<size_t>(f) * nv + i];
      const Pose pose = VehiclePose(fs, plan.vehicles[i], plan.s_ego0);
      a.depth_m = static_cast<float>(VehicleToCamera(fs, pose, 0, 0, 0.8).z);
      if (a.depth_m > kMaxVehicleDepth) continue;  // not drawn
      const std::vector<ProjectedPart> parts = ProjectVehicle(cam, fs, pose, plan.parts[i]);
      double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
      for (const ProjectedPart& pp : parts) {
        for (const auto& p : pp.hull) {
          x0 = std::min(x0, p.x);
          y0 = std::min(y0, p.y);
          x1 = std::max(x1, p.x);
          y1 = std::max(y1, p.y);
        }
      }
      if (parts.empty() || x1 <= x0 || y1 <= y0) continue;
      const double cx0 = std::max(0.0, x0), cy0 = std::max(0.0, y0);
      const double cx1 = std::min<double>(cam.width, x1), cy1 = std::min<double>(cam.height, y1);
      if (cx1 - cx0 < 2 || cy1 - cy0 < 2) continue;
      double total = 0, in_frame = 0;
      SilhouetteArea(parts, cv::Rect2d(x0, y0, x1 - x0, y1 - y0), cam.width, cam.height, &total, &in_frame);
      const double seen = static_cast<double>(pixels[i + 1]);
      if (seen < 1 || in_frame < 1) continue;
      a.visible = true;
      a.cx = static_cast<float>(0.5 * (cx0 + cx1));
      a.cy = static_cast<float>(0.5 * (cy0 + cy1));
      a.w = static_cast<float>(cx1 - cx0);
      a.h = static_cast<float>(cy1 - cy0);
      a.in_frame_fraction = static_cast<float>(std::clamp(in_frame / std::max(1.0, total), 0.0, 1.0));
      a.occluded_fraction = static_cast<float>(std::clamp(1 - seen / in_frame, 0.0, 1.0));
      a.detectable = a.w >= min_w && a.h >= min_h && a.in_frame_fraction >= 0.6f && a.occluded_fraction <= 0.3f;
      const double size = std::min(1.0, a.h / (cam.height / 12.0));
      const double score = 0.55 + 0.45 * size * (1 - a.occluded_fraction) * a.in_frame_fraction;
      a.score = static_cast<float>(std::round(score * 1e4) / 1e4);
    }
  }
}

formats::TracksFile MakeTracks(const Scene::Impl& impl, bool boxes) {
  formats::TracksFile file;
  file.has_class = true;
  file.has_failed = !boxes;
  file.has_score = boxes;
  const size_t nv = impl.plan.vehicles.size();
  for (size_t i = 0; i < nv; ++i) {
    formats::Track t;
    t.sequence = impl.plan.options.sequence;
    t.track_id = impl.plan.vehicles[i].info.track_id;
    t.cls = ClassName(impl.plan.vehicles[i].info.cls);
    for (int f = 0; f < impl.plan.options.frames; ++f) {
      const VehicleFrame& a = impl.annotations[static_cast<size_t>(f) * nv + i];
      if (!(boxes ? a.detectable : a.visible)) continue;
      formats::Observation o;
      o.frame = f;
      o.cx = a.cx;
      o.cy = a.cy;
      o.w = a.w;
      o.h = a.h;
      o.score = boxes ? a.score : 1.0f;
      t.observations.push_back(o);
    }
    if (!t.observations.empty()) file.tracks.push_back(std::move(t));
  }
  return file;
}

// Frame ranges [first, last] where pred holds.
template <typename Pred>
nlohmann::ordered_json Ranges(int frames, Pred pred) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  int start = -1;
  for (int f = 0; f <= frames; ++f) {
    const bool on = f < frames && pred(f);
    if (on && start < 0) start = f;
    if (!on && start >= 0) {
      out.push_back({start, f - 1});
      start = -1;
    }
  }
  return out;
}

// Rounds to a decimal unit (0.01, 0.001) so that the JSON shows short numbers.
double Round(double v, double unit) {
  const double scale = std::round(1 / unit);
  return std::round(v * scale) / scale;
}

}  // namespace

Scene::Scene(const SceneOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->plan = PlanScene(options);
  for (const VehiclePlan& v : impl_->plan.vehicles) impl_->infos.push_back(v.info);
  Annotate(*impl_);
}
Scene::~Scene() = default;

const SceneOptions& Scene::options() const { return impl_->plan.options; }
const std::string& Scene::sequence() const { return impl_->plan.options.sequence; }
int Scene::num_frames() const { return impl_->plan.options.frames; }
const std::vector<VehicleInfo>& Scene::vehicles() const { return impl_->infos; }
const VehicleFrame& Scene::annotation(int frame, size_t vehicle) const {
  return impl_->annotations.at(static_cast<size_t>(frame) * impl_->plan.vehicles.size() + vehicle);
}
double Scene::lighting_gain(int frame) const { return impl_->plan.frames.at(static_cast<size_t>(frame)).gain; }

void Scene::Render(int frame, cv::Mat& bgr) const {
  if (frame < 0 || frame >= num_frames()) throw std::out_of_range("synth: frame " + std::to_string(frame) + " out of range");
  RenderFrame(impl_->plan, frame, &bgr, nullptr);
}

formats::TracksFile Scene::Truth() const { return MakeTracks(*impl_, false); }
formats::TracksFile Scene::Boxes() const { return MakeTracks(*impl_, true); }

namespace {

// One vehicle of scene.json: what it is, how it drives, and when it is visible, detectable and
// occluded.
nlohmann::ordered_json VehicleJson(const Scene::Impl& impl, size_t i) {
  using Json = nlohmann::ordered_json;
  const ScenePlan& plan = impl.plan;
  const SceneOptions& o = plan.options;
  const size_t nv = plan.vehicles.size();
  const VehiclePlan& v = plan.vehicles[i];
  const VehicleInfo& info = v.info;
  auto ann = [&](int f) -> const VehicleFrame& { return impl.annotations[static_cast<size_t>(f) * nv + i]; };
  int first = -1, last = -1, visible = 0, detectable = 0;
  double max_occ = 0;
  for (int f = 0; f < o.frames; ++f) {
    if (!ann(f).visible) continue;
    if (first < 0) first = f;
    last = f;
    ++visible;
    detectable += ann(f).detectable ? 1 : 0;
    max_occ = std::max(max_occ, static_cast<double>(ann(f).occluded_fraction));
  }
  Json lane_changes = Json::array();
  for (const LaneChange& lc : info.lane_changes) {
    lane_changes.push_back({{"start_frame", lc.start_frame}, {"end_frame", lc.end_frame}, {"from", lc.from_lane}, {"to", lc.to_lane}});
  }
  Json jv;
  jv["track_id"] = info.track_id;
  jv["class"] = ClassName(info.cls);
  jv["role"] = info.role;
  jv["carriageway"] = info.opposite ? "opposite" : "same";
  jv["direction"] = info.opposite ? "oncoming" : "same";
  if (info.opposite) jv["key_frame"] = info.key_frame;
  jv["start_lane"] = info.start_lane;
  jv["lane_changes"] = lane_changes;
  jv["start_offset_m"] = Round(v.z0, 0.01);
  jv["mean_speed_mps"] = Round(info.mean_speed_mps, 0.01);
  jv["size_m"] = {{"length", Round(info.length_m, 0.001)}, {"width", Round(info.width_m, 0.001)}, {"height", Round(info.height_m, 0.001)}};
  jv["colour_bgr"] = info.colour_bgr;
  jv["first_visible_frame"] = first;
  jv["last_visible_frame"] = last;
  jv["visible_frames"] = visible;
  jv["detectable_frames"] = detectable;
  jv["max_occluded_fraction"] = Round(max_occ, 0.001);
  jv["occluded_frames"] = Ranges(o.frames, [&](int f) {
    return ann(f).visible && ann(f).w * ann(f).h >= 64 && ann(f).occluded_fraction >= 0.1f;
  });
  jv["detectable_ranges"] = Ranges(o.frames, [&](int f) { return ann(f).detectable; });
  return jv;
}

}  // namespace

std::string Scene::SceneJson(const std::string& video) const {
  const ScenePlan& plan = impl_->plan;
  const SceneOptions& o = plan.options;
  using Json = nlohmann::ordered_json;
  Json j;
  j["format"] = "trajcast-synth-scene";
  j["version"] = 1;
  j["sequence"] = o.sequence;
  j["seed"] = o.seed;
  j["frames"] = o.frames;
  j["width"] = o.width;
  j["height"] = o.height;
  j["fps"] = o.fps;
  j["video"] = video;
  j["truth"] = "truth.csv";
  j["boxes"] = "boxes.csv";
  const Camera& cam = plan.camera;
  j["camera"] = {{"focal_px", cam.f},
                 {"cx", cam.cx},
                 {"cy", cam.cy},
                 {"height_m", kCameraHeight},
                 {"pitch_deg", Round(plan.ego.pitch0 * 180 / kPi, 0.01)},
                 {"horizontal_fov_deg", Round(2 * std::atan(cam.cx / cam.f) * 180 / kPi, 0.1)}};
  j["road"] = {{"lane_width_m", kLaneWidth},
               {"lanes", {{{"name", "left"}, {"d_m", kSameLaneD[0]}},
                          {{"name", "centre"}, {"d_m", kSameLaneD[1]}},
                          {{"name", "right"}, {"d_m", kSameLaneD[2]}},
                          {{"name", "opposite_inner"}, {"d_m", kOppositeLaneD[0]}},
                          {{"name", "opposite_outer"}, {"d_m", kOppositeLaneD[1]}}}},
               {"ego_lane", "centre"},
               {"ego_mean_speed_mps", Round(plan.ego.v0, 0.01)}};
  j["lighting"] = {{"kind", "cloud shadow (global brightness ramp)"},
                   {"dim_start_frame", plan.dim0},
                   {"dim_end_frame", std::min(plan.dim1, o.frames - 1)},
                   {"bright_start_frame", std::min(plan.rise0, o.frames - 1)},
                   {"bright_end_frame", std::min(plan.rise1, o.frames - 1)},
                   {"min_gain", Round(plan.min_gain, 0.001)}};
  j["rules"] = {{"truth", "every frame in which the clipped silhouette box is at least 2x2 px and the vehicle is not fully hidden"},
                {"boxes", "truth rows with w >= width/80, h >= height/80, in_frame_fraction >= 0.6, occluded_fraction <= 0.3"},
                {"occluded", "frames with occluded_fraction >= 0.1 (hidden by nearer vehicles or the hood) and a box of at least 64 px^2"},
                {"max_depth_m", kMaxVehicleDepth}};
  Json vehicles = Json::array();
  Json candidates = Json::array();
  for (size_t i = 0; i < plan.vehicles.size(); ++i) {
    vehicles.push_back(VehicleJson(*impl_, i));
    if (plan.vehicles[i].info.opposite) candidates.push_back(plan.vehicles[i].info.track_id);
  }
  j["vehicles"] = vehicles;
  j["failure_candidates"] = candidates;
  return j.dump(2) + "\n";
}

// ---- writing a scene directory ----
namespace {

class StagingDir {
 public:
  explicit StagingDir(const std::string& dir) : path_((fs::path(dir) / (".synth-staging-" + std::to_string(::getpid()))).string()) {
    std::error_code ec;
    fs::remove_all(path_, ec);
    formats::EnsureDirectory(path_);
  }
  ~StagingDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

void MoveInto(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  if (fs::is_directory(to)) fs::remove_all(to, ec);
  fs::rename(from, to, ec);
  if (ec) throw std::runtime_error("synth: cannot move '" + from.string() + "' to '" + to.string() + "': " + ec.message());
}

}  // namespace

WriteResult WriteScene(const Scene& scene, const std::string& dir, const WriteOptions& options) {
  const auto& progress = options.progress;
  formats::EnsureDirectory(dir);
  StagingDir staging(dir);
  const fs::path stage(staging.path());
  const SceneOptions& o = scene.options();
  WriteResult result;
  cv::Mat frame;
  {
    const std::string video_path = (stage / "video.mp4").string();
    cv::VideoWriter writer;
    if (!options.png_frames) {
      writer.open(video_path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), o.fps, cv::Size(o.width, o.height), true);
    }
    if (writer.isOpened()) {
      result.video = "video.mp4";
      for (int f = 0; f < scene.num_frames(); ++f) {
        scene.Render(f, frame);
        writer.write(frame);
        if (progress) progress(f + 1, scene.num_frames());
      }
      writer.release();
      std::error_code ec;
      if (!fs::exists(video_path) || fs::file_size(video_path, ec) == 0) {
        throw std::runtime_error("synth: cv::VideoWriter wrote nothing to '" + video_path + "'");
      }
    } else {
      result.used_frames_fallback = true;
      result.video = "frames/%06d.png";
      if (!options.png_frames) {
        std::fprintf(stderr, "synth: warning: cv::VideoWriter cannot open an mp4v video; writing PNG frames to %s/frames/\n",
                     dir.c_str());
      }
      formats::EnsureDirectory((stage / "frames").string());
      char name[32];
      for (int f = 0; f < scene.num_frames(); ++f) {
        scene.Render(f, frame);
        std::snprintf(name, sizeof name, "%06d.png", f);
        const std::string path = (stage / "frames" / name).string();
        if (!cv::imwrite(path, frame)) throw std::runtime_error("synth: cannot write '" + path + "'");
        if (progress) progress(f + 1, scene.num_frames());
      }
    }
  }
  const formats::TracksFile truth = scene.Truth(), boxes = scene.Boxes();
  for (const auto& t : truth.tracks) result.truth_rows += t.observations.size();
  for (const auto& t : boxes.tracks) result.box_rows += t.observations.size();
  formats::WriteTracksCsv((stage / "truth.csv").string(), truth);
  formats::WriteTracksCsv((stage / "boxes.csv").string(), boxes);
  formats::WriteFileAtomically((stage / "scene.json").string(), scene.SceneJson(result.video));

  // Everything is complete: move it into place, one rename per entry.
  const fs::path out(dir);
  std::error_code ec;
  if (result.used_frames_fallback) {
    MoveInto(stage / "frames", out / "frames");
    fs::remove(out / "video.mp4", ec);  // a stale video of an earlier run would contradict scene.json
  } else {
    MoveInto(stage / "video.mp4", out / "video.mp4");
    fs::remove_all(out / "frames", ec);
  }
  MoveInto(stage / "truth.csv", out / "truth.csv");
  MoveInto(stage / "boxes.csv", out / "boxes.csv");
  MoveInto(stage / "scene.json", out / "scene.json");
  return result;
}

}  // namespace trajcast::synth
