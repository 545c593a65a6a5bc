// The scene planner: ego motion, road curvature, lighting, and the vehicles' kinematics in road
// coordinates. Vehicles are placed by role (a scripted situation with seeded parameters), each
// drawn until it neither overlaps the ego nor an already placed vehicle in any frame and is in view
// long enough; the draws come from one SplitMix64 stream, so the plan is a function of the options.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "toolchain/synth/synth_internal.h"

namespace trajcast::synth {
namespace {

constexpr int kAttempts = 400;

struct Palette {
  const char* name;
  cv::Scalar bgr;
};
const Palette kCarColours[] = {
    {"white", {232, 232, 230}}, {"silver", {188, 190, 192}}, {"black", {34, 34, 36}},   {"dark blue", {105, 50, 25}},
    {"red", {35, 35, 175}},     {"grey", {112, 112, 110}},   {"dark green", {52, 82, 42}}, {"beige", {150, 185, 200}},
    {"light blue", {195, 150, 95}}, {"yellow", {40, 185, 225}}, {"maroon", {45, 40, 120}}, {"orange", {30, 110, 220}},
};
const Palette kTrailerColours[] = {
    {"white", {236, 236, 234}}, {"light grey", {200, 200, 198}}, {"blue", {150, 85, 35}}, {"dark red", {40, 40, 140}},
    {"green", {70, 120, 50}},
};

class Planner {
 public:
  explicit Planner(ScenePlan& plan) : plan_(plan), rng_(plan.options.seed * 0x9e3779b97f4a7c15ull + 0x5eed) {}

  void Run();

 private:
  double T() const { return static_cast<double>(plan_.options.frames) / plan_.options.fps; }
  VehiclePlan Draw(const std::string& role, int index, int opposite_index, int num_opposite);
  void DrawSameDirection(const std::string& role, VehiclePlan& v);
  void DrawOncoming(VehiclePlan& v, int k, int num_opposite);
  void AddLaneChange(VehiclePlan& v, double t0, int from, int to);
  void SetClass(VehiclePlan& v, VehicleClass cls);
  bool Conflicts(const VehiclePlan& v) const;
  int FramesInView(const VehiclePlan& v) const;
  cv::Rect2d ImageBox(const VehiclePlan& v, int frame) const;
  bool HidesOncoming(const VehiclePlan& v) const;
  void Accept(VehiclePlan v);

  ScenePlan& plan_;
  Rng rng_;
  int last_colour_ = -1;
  bool fallback_hides_ = false;
  // Image boxes of the oncoming vehicles in the frames after their key frame: the same-direction
  // traffic is drawn so that it does not hide them there (they must be detected to fail).
  std::vector<std::pair<int, cv::Rect2d>> protected_;
};

void Planner::SetClass(VehiclePlan& v, VehicleClass cls) {
  v.info.cls = cls;
  switch (cls) {
    case VehicleClass::kCar:
      v.info.length_m = rng_.Uniform(4.2, 4.9);
      v.info.width_m = rng_.Uniform(1.72, 1.9);
      v.info.height_m = rng_.Uniform(1.38, 1.55);
      break;
    case VehicleClass::kVan:
      v.info.length_m = rng_.Uniform(4.9, 5.7);
      v.info.width_m = rng_.Uniform(1.95, 2.08);
      v.info.height_m = rng_.Uniform(2.0, 2.5);
      break;
    case VehicleClass::kTruck:
      v.info.length_m = rng_.Uniform(10.5, 13.5);
      v.info.width_m = 2.5;
      v.info.height_m = rng_.Uniform(3.6, 4.0);
      break;
  }
  // Colours: never the same as the previous vehicle's.
  const int n = cls == VehicleClass::kTruck ? static_cast<int>(std::size(kTrailerColours)) : static_cast<int>(std::size(kCarColours));
  int c = rng_.Int(n);
  if (c == last_colour_) c = (c + 1) % n;
  last_colour_ = c;
  v.colour = cls == VehicleClass::kTruck ? kTrailerColours[c].bgr : kCarColours[c].bgr;
  v.second_colour = kCarColours[rng_.Int(static_cast<int>(std::size(kCarColours)))].bgr;
  if (cls == VehicleClass::kVan && rng_.Coin(0.5)) v.colour = kCarColours[0].bgr;  // vans are often white
}

VehiclePlan Planner::Draw(const std::string& role, int index, int opposite_index, int num_opposite) {
  VehiclePlan v;
  v.info.track_id = index + 1;
  v.info.role = role;
  v.amp = rng_.Uniform(0.2, 0.8);
  v.period = rng_.Uniform(6.0, 14.0);
  v.phase = rng_.Uniform(0, 2 * kPi);
  if (role == "opposite") {
    DrawOncoming(v, opposite_index, num_opposite);
  } else {
    DrawSameDirection(role, v);
  }
  return v;
}

void Planner::AddLaneChange(VehiclePlan& v, double t0, int from, int to) {
  const double dur = std::min(rng_.Uniform(2.5, 3.6), std::max(0.8, 0.4 * T()));
  v.lane_changes.push_back({t0, dur, from, to});
}

void Planner::DrawSameDirection(const std::string& role, VehiclePlan& v) {
  const double ve = plan_.ego.v0, T = this->T();
  if (role == "lead_lane_change") {
    // The car ahead in the ego's lane moves out (mostly left, then speeds up) and uncovers the truck.
    SetClass(v, rng_.Coin(0.8) ? VehicleClass::kCar : VehicleClass::kVan);
    v.lane0 = 1;
    v.z0 = rng_.Uniform(20, 32);
    v.v = ve + rng_.Uniform(-0.3, 0.8);
    const double t0 = T * rng_.Uniform(0.1, 0.3);
    const bool left = rng_.Coin(0.7);
    AddLaneChange(v, t0, 1, left ? 0 : 2);
    if (left) v.speed_changes.push_back({t0, 4.0, rng_.Uniform(1.5, 4.0)});
  } else if (role == "truck_ahead") {
    SetClass(v, VehicleClass::kTruck);
    v.lane0 = 1;
    v.z0 = rng_.Uniform(55, 80);
    v.v = ve + rng_.Uniform(-1.2, -0.2);
    v.amp = rng_.Uniform(0.1, 0.3);
  } else if (role == "overtaken") {
    SetClass(v, rng_.Coin(0.7) ? VehicleClass::kCar : VehicleClass::kVan);
    v.lane0 = 2;
    v.z0 = rng_.Uniform(28, 55);
    const double pass = T * rng_.Uniform(0.5, 0.8);
    v.v = ve + std::clamp(-(v.z0 + rng_.Uniform(8, 14)) / pass, -9.0, -2.5);
  } else if (role == "overtaker") {
    // Comes from behind in the left lane; often cuts in ahead of the ego and slows to the traffic.
    SetClass(v, VehicleClass::kCar);
    v.lane0 = 0;
    v.z0 = rng_.Uniform(-25, -8);
    const double dv = rng_.Uniform(3.5, 7.0);
    v.v = ve + dv;
    if (rng_.Coin(0.65)) {
      const double ahead = rng_.Uniform(12, 25);
      const double tc = (ahead - v.z0) / dv;
      AddLaneChange(v, tc, 0, 1);
      v.speed_changes.push_back({tc + 0.5, 4.0, -dv - rng_.Uniform(0.5, 1.5)});
    }
  } else if (role == "far_right") {
    const int k = rng_.Int(3);
    SetClass(v, k == 0 ? VehicleClass::kCar : k == 1 ? VehicleClass::kVan : VehicleClass::kTruck);
    v.lane0 = 2;
    v.z0 = rng_.Uniform(80, 130);
    v.v = ve + rng_.Uniform(-3.0, 0.5);
  } else if (role == "far_left") {
    SetClass(v, rng_.Coin(0.75) ? VehicleClass::kCar : VehicleClass::kVan);
    v.lane0 = 0;
    v.z0 = rng_.Uniform(65, 115);
    v.v = ve + rng_.Uniform(-0.5, 3.0);
    if (rng_.Coin(0.5)) AddLaneChange(v, T * rng_.Uniform(0.3, 0.7), 0, 1);
  } else {  // "extra"
    const int k = rng_.Int(3);
    SetClass(v, k == 0 ? VehicleClass::kVan : k == 1 && rng_.Coin(0.5) ? VehicleClass::kTruck : VehicleClass::kCar);
    v.lane0 = rng_.Int(3);
    v.z0 = rng_.Uniform(-20, 150);
    v.v = ve + rng_.Uniform(-6, 6);
    if (rng_.Coin(0.4)) {
      const int to = v.lane0 == 0 ? 1 : v.lane0 == 2 ? 1 : (rng_.Coin(0.5) ? 0 : 2);
      AddLaneChange(v, T * rng_.Uniform(0.1, 0.8), v.lane0, to);
    }
  }
}

// The k-th of num_opposite vehicles on the opposite carriageway.
void Planner::DrawOncoming(VehiclePlan& v, int k, int num_opposite) {
  const double ve = plan_.ego.v0;
  SetClass(v, k == 0 ? (rng_.Coin(0.7) ? VehicleClass::kCar : VehicleClass::kVan)
                     : (rng_.Coin(0.4) ? VehicleClass::kTruck : rng_.Coin(0.5) ? VehicleClass::kVan : VehicleClass::kCar));
  v.info.opposite = true;
  v.lane0 = 3 + rng_.Int(2);
  const double speed = rng_.Uniform(22, 30);
  v.v = -speed;
  v.amp = rng_.Uniform(0.1, 0.4);
  // Timed to be 45-75 m ahead at the first frame of a 51-frame window (the paper's windows start
  // at k * (beta + 1), beta = 50), windows spread over the scene; in shorter scenes 45-75 m ahead
  // at frame k * frames / num_opposite.
  const double closing = ve + speed;
  const int windows = plan_.options.frames / 51;
  double t_pass = 0;
  if (windows >= num_opposite && windows >= 2) {
    const int w = static_cast<int>((k + 0.5) * windows / num_opposite);
    v.key_frame = w * 51;
  } else {
    v.key_frame = plan_.options.frames * k / num_opposite;
  }
  t_pass = v.key_frame / plan_.options.fps + rng_.Uniform(45, 75) / closing;
  v.z0 = closing * t_pass;
}

bool Planner::Conflicts(const VehiclePlan& v) const {
  const double gap = 4.0;
  const int frames = plan_.options.frames;
  // Check also two seconds beyond the scene's ends: nothing drives through anything off screen.
  const int margin = static_cast<int>(std::lround(2 * plan_.options.fps));
  for (int f = -margin; f < frames + margin; ++f) {
    const double t = f / plan_.options.fps;
    const double s = v.S(t, plan_.s_ego0), d = v.D(t);
    // The ego.
    if (std::abs(d - plan_.ego.D(t)) < (v.info.width_m + 1.85) / 2 + 0.6 &&
        std::abs(s - (plan_.s_ego0 + plan_.ego.S(t))) < (v.info.length_m + 4.6) / 2 + gap) {
      return true;
    }
    for (size_t j = 0; j < plan_.vehicles.size(); ++j) {
      const VehiclePlan& o = plan_.vehicles[j];
      const double so = o.S(t, plan_.s_ego0), dd = o.D(t);
      if (std::abs(d - dd) < (v.info.width_m + o.info.width_m) / 2 + 0.6 &&
          std::abs(s - so) < (v.info.length_m + o.info.length_m) / 2 + gap) {
        return true;
      }
    }
  }
  return false;
}

int Planner::FramesInView(const VehiclePlan& v) const {
  int n = 0;
  for (const FrameState& fs : plan_.frames) {
    const Pose pose = VehiclePose(fs, v, plan_.s_ego0);
    const cv::Point3d c = VehicleToCamera(fs, pose, 0, 0, 0.8);
    if (c.z < 3 || c.z > 160) continue;
    const cv::Point2d p = Project(plan_.camera, c);
    if (p.x >= 0 && p.x < plan_.camera.width && p.y >= 0 && p.y < plan_.camera.height) ++n;
  }
  return n;
}

cv::Rect2d Planner::ImageBox(const VehiclePlan& v, int frame) const {
  const FrameState& fs = plan_.frames[static_cast<size_t>(frame)];
  const std::vector<Part> parts = VehicleParts(v);
  const std::vector<ProjectedPart> projected = ProjectVehicle(plan_.camera, fs, VehiclePose(fs, v, plan_.s_ego0), parts);
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const ProjectedPart& pp : projected) {
    for (const auto& p : pp.hull) {
      x0 = std::min(x0, p.x);
      y0 = std::min(y0, p.y);
      x1 = std::max(x1, p.x);
      y1 = std::max(y1, p.y);
    }
  }
  if (x1 <= x0) return {};
  const cv::Rect2d box(x0, y0, x1 - x0, y1 - y0);
  return box & cv::Rect2d(0, 0, plan_.camera.width, plan_.camera.height);
}

bool Planner::HidesOncoming(const VehiclePlan& v) const {
  for (const auto& [frame, box] : protected_) {
    const cv::Rect2d b = ImageBox(v, frame);
    if ((b & box).area() > 0.1 * box.area()) return true;
  }
  return false;
}

void Planner::Run() {
  const SceneOptions& o = plan_.options;
  const int total = o.vehicles;
  const int num_opposite = std::max(1, total / 4);
  const int num_same = total - num_opposite;
  const char* const kRoles[] = {"lead_lane_change", "truck_ahead", "overtaken", "overtaker", "far_right", "far_left"};
  std::vector<std::string> roles;
  for (int i = 0; i < num_same; ++i) roles.push_back(i < 6 ? kRoles[i] : "extra");
  for (int i = 0; i < num_opposite; ++i) roles.push_back("opposite");
  const int need = std::min(50, o.frames / 3);
  // The oncoming vehicles first (nothing on our side can collide with them), so that our traffic
  // can be kept from hiding them at their key frames; track ids still number ours first.
  std::vector<size_t> order;
  for (size_t i = 0; i < roles.size(); ++i) {
    if (roles[i] == "opposite") order.push_back(i);
  }
  for (size_t i = 0; i < roles.size(); ++i) {
    if (roles[i] != "opposite") order.push_back(i);
  }
  std::vector<std::pair<size_t, size_t>> placed;  // (role index, index in plan_.vehicles)
  int opposite_index = 0;
  for (size_t i : order) {
    const int index = static_cast<int>(i);
    const bool opp = roles[i] == "opposite";
    bool done = false;
    VehiclePlan fallback_candidate;
    bool have_fallback = false;
    for (int attempt = 0; attempt < kAttempts && !done; ++attempt) {
      // After half the attempts, any role may become a generic vehicle (dense or short scenes).
      const std::string role = (!opp && attempt >= kAttempts / 2) ? "extra" : roles[i];
      VehiclePlan v = Draw(role, index, opposite_index, num_opposite);
      if (Conflicts(v)) continue;
      const bool hides = !opp && HidesOncoming(v);
      if (!hides && FramesInView(v) >= need) {
        placed.emplace_back(i, plan_.vehicles.size());
        Accept(std::move(v));
        done = true;
      } else if (!have_fallback || (!hides && fallback_hides_)) {
        fallback_hides_ = hides;
        fallback_candidate = std::move(v);
        have_fallback = true;
      }
    }
    if (!done && have_fallback) {
      placed.emplace_back(i, plan_.vehicles.size());
      Accept(std::move(fallback_candidate));
      done = true;
    }
    if (!done) {
      // Last resort: far ahead at the ego's speed, lanes in turn, spaced apart.
      VehiclePlan v = Draw("extra", index, opposite_index, num_opposite);
      v.info.role = "parked_far";
      v.lane_changes.clear();
      v.speed_changes.clear();
      v.lane0 = index % 3;
      v.v = plan_.ego.v0;
      v.amp = 0;
      v.z0 = 220 + 25.0 * index;
      placed.emplace_back(i, plan_.vehicles.size());
      Accept(std::move(v));
    }
    if (opp) {
      const VehiclePlan& v = plan_.vehicles.back();
      for (int f = v.key_frame; f < std::min(o.frames, v.key_frame + 10); f += 3) {
        const cv::Rect2d box = ImageBox(v, f);
        if (box.area() > 0) protected_.emplace_back(f, box);
      }
      ++opposite_index;
    }
  }
  // Back to role order (ours first, then the oncoming ones); renumber the track ids.
  std::sort(placed.begin(), placed.end());
  std::vector<VehiclePlan> vehicles;
  for (const auto& [role_index, at] : placed) {
    vehicles.push_back(std::move(plan_.vehicles[at]));
    vehicles.back().info.track_id = static_cast<int64_t>(vehicles.size());
  }
  plan_.vehicles = std::move(vehicles);
}

void Planner::Accept(VehiclePlan v) {
  v.info.track_id = static_cast<int64_t>(plan_.vehicles.size()) + 1;
  v.info.start_lane = LaneName(v.lane0);
  v.info.mean_speed_mps = std::abs(v.v);
  v.info.key_frame = v.key_frame;
  for (int c = 0; c < 3; ++c) v.info.colour_bgr[static_cast<size_t>(c)] = static_cast<int>(v.colour[c]);
  const int last = plan_.options.frames - 1;
  for (const LaneChangePlan& lc : v.lane_changes) {
    LaneChange info;
    info.start_frame = std::clamp(static_cast<int>(std::lround(lc.t0 * plan_.options.fps)), 0, last);
    info.end_frame = std::clamp(static_cast<int>(std::lround((lc.t0 + lc.duration) * plan_.options.fps)), 0, last);
    info.from_lane = LaneName(lc.from);
    info.to_lane = LaneName(lc.to);
    v.info.lane_changes.push_back(info);
  }
  plan_.vehicles.push_back(std::move(v));
}

}  // namespace

void ValidateOptions(const SceneOptions& o) {
  auto bad = [](const std::string& what) { throw std::runtime_error("synth: " + what); };
  if (o.frames < 2 || o.frames > 100000) bad("--frames must be in 2..100000, got " + std::to_string(o.frames));
  if (o.vehicles < 2 || o.vehicles > 40) bad("--vehicles must be in 2..40, got " + std::to_string(o.vehicles));
  if (o.width < 64 || o.width > 4096) bad("--width must be in 64..4096, got " + std::to_string(o.width));
  if (o.height < 64 || o.height > 4096) bad("--height must be in 64..4096, got " + std::to_string(o.height));
  if (!(o.fps >= 1 && o.fps <= 240)) bad("--fps must be in 1..240, got " + std::to_string(o.fps));
  if (o.sequence.find(',') != std::string::npos || o.sequence.find('\n') != std::string::npos) {
    bad("the sequence name must not contain commas or newlines");
  }
}

ScenePlan PlanScene(const SceneOptions& options) {
  ValidateOptions(options);
  ScenePlan plan;
  plan.options = options;
  if (plan.options.sequence.empty()) plan.options.sequence = "synth_seed" + std::to_string(options.seed);
  Camera& cam = plan.camera;
  cam.width = options.width;
  cam.height = options.height;
  cam.f = 0.8 * options.width;  // ~64 degrees horizontal field of view
  cam.cx = 0.5 * options.width;
  cam.cy = 0.5 * options.height;

  Rng r(options.seed ^ 0xa0761f29c3b5e6d1ull);
  EgoPlan& e = plan.ego;
  e.v0 = r.Uniform(23.5, 26.5);
  e.phase = r.Uniform(0, 2 * kPi);
  e.wander_phase = r.Uniform(0, 2 * kPi);
  e.weave_phase = r.Uniform(0, 2 * kPi);
  e.jitter_phase = r.Uniform(0, 2 * kPi);
  e.pitch_phase = r.Uniform(0, 2 * kPi);
  e.bump_phase = r.Uniform(0, 2 * kPi);
  plan.s_ego0 = r.Uniform(0, 2000);
  const double sign = r.Coin(0.5) ? 1 : -1;
  plan.curv_a = {sign * r.Uniform(0.5e-3, 0.9e-3), r.Uniform(0.15e-3, 0.35e-3)};
  plan.curv_w = {2 * kPi / r.Uniform(900, 1400), 2 * kPi / r.Uniform(350, 600)};
  plan.curv_p = {r.Uniform(0, 2 * kPi), r.Uniform(0, 2 * kPi)};

  // The cloud shadow: dims at about a third of the scene, clears at about 60 %.
  const int n = options.frames;
  const double fps = options.fps;
  plan.dim0 = static_cast<int>(n * r.Uniform(0.30, 0.38));
  plan.dim1 = plan.dim0 + std::max(1, static_cast<int>(std::min(fps * r.Uniform(1.0, 1.8), 0.1 * n)));
  plan.rise0 = std::max(plan.dim1 + 1, static_cast<int>(n * r.Uniform(0.58, 0.64)));
  plan.rise1 = plan.rise0 + std::max(1, static_cast<int>(std::min(fps * r.Uniform(1.2, 2.0), 0.1 * n)));
  plan.min_gain = r.Uniform(0.55, 0.65);

  plan.frames.reserve(static_cast<size_t>(n));
  for (int f = 0; f < n; ++f) plan.frames.push_back(MakeFrameState(plan, f / fps));

  Planner planner(plan);
  planner.Run();
  for (const VehiclePlan& v : plan.vehicles) plan.parts.push_back(VehicleParts(v));

  // Vignette (darker corners), as a multiplier image for cv::multiply with scale 1/255.
  plan.vignette.create(options.height, options.width, CV_8UC3);
  for (int y = 0; y < options.height; ++y) {
    cv::Vec3b* row = plan.vignette.ptr<cv::Vec3b>(y);
    const double dy = (y - cam.cy) / cam.cy;
    for (int x = 0; x < options.width; ++x) {
      const double dx = (x - cam.cx) / cam.cx;
      const auto v = static_cast<uint8_t>(std::lround(255.0 * (1.0 - 0.22 * 0.5 * (dx * dx + dy * dy))));
      row[x] = cv::Vec3b(v, v, v);
    }
  }
  return plan;
}

}  // namespace trajcast::synth
