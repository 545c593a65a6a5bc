// Internals of trajcast_synth shared by the planner (plan.cc), the geometry (geometry.cc), the
// renderer (render.cc) and the annotation and output code (scene.cc). Not installed.
#ifndef TRAJCAST_TOOLCHAIN_SYNTH_SYNTH_INTERNAL_H_
#define TRAJCAST_TOOLCHAIN_SYNTH_SYNTH_INTERNAL_H_

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "toolchain/synth/synth.h"

namespace trajcast::synth {

inline constexpr double kPi = 3.14159265358979323846;

// SplitMix64: tiny, fully specified, identical on every platform (std:: distributions are not).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  int Int(int n) { return static_cast<int>(Next() % static_cast<uint64_t>(n)); }  // 0..n-1
  bool Coin(double p) { return Uniform() < p; }

 private:
  uint64_t state_;
};

// A deterministic hash of (seed, index, salt) to [0, 1): road texture, trees, posts.
inline double Hash01(uint64_t seed, int64_t index, uint64_t salt) {
  Rng r(seed ^ (static_cast<uint64_t>(index) * 0xd1b54a32d192ed03ull) ^ (salt * 0x8cb92ba72f3d8dd7ull));
  return r.Uniform();
}

// ---- road layout (metres, d across the road, 0 = centre of the ego's lane, right positive) ----
inline constexpr double kLaneWidth = 3.6;
inline constexpr double kSameLaneD[3] = {-3.6, 0.0, 3.6};     // left, centre, right
inline constexpr double kOppositeLaneD[2] = {-12.4, -16.0};  // inner, outer
inline constexpr double kSameLeftEdge = -5.4, kSameRightEdge = 5.4;
inline constexpr double kSameAsphaltLeft = -6.0, kSameAsphaltRight = 8.0;
inline constexpr double kOppAsphaltLeft = -18.8, kOppAsphaltRight = -10.0;
inline constexpr double kOppLeftEdge = -17.8, kOppRightEdge = -10.6, kOppLaneLine = -14.2;
inline constexpr double kCameraHeight = 1.4;
inline constexpr double kNearPlane = 0.5;   // camera-space depth clip (m)
inline constexpr double kZMin = -80.0;      // road geometry table range, relative to the ego
inline constexpr double kZMax = 900.0;
inline constexpr double kZStep = 1.0;
inline constexpr double kMaxVehicleDepth = 300.0;  // vehicles farther than this are not drawn
inline constexpr double kFadeDepth = 240.0;        // and fade into the haze from here

// The ego camera and the road's relative geometry in one frame.
struct FrameState {
  double t = 0;
  double s_ego = 0;      // ego position along the road (m)
  double d_ego = 0;      // ego lateral position (m)
  double v_ego = 0;      // ego speed (m/s)
  double yaw = 0;        // camera yaw relative to the road tangent (rad, right positive)
  double pitch = 0;      // camera pitch (rad, nose down positive)
  double heading = 0;    // camera heading in the world (road heading at s_ego + yaw), for the sky
  double gain = 1;       // global brightness
  // The road centreline relative to the ego's road point, sampled every kZStep from kZMin:
  // position (x right, z forward; m) and tangent angle (rad) at along-road distance z.
  std::vector<double> cx, cz, ch;
};

struct Camera {
  double f = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
};

// Camera space: x right, y down, z forward (m).
cv::Point3d RoadToCamera(const FrameState& fs, double z, double d, double height);
// A point in a vehicle's frame (a right, b forward, y up; m) at road pose (z, d, heading angle
// relative to the road tangent, rad).
struct Pose {
  double z = 0, d = 0, heading = 0;
};
cv::Point3d VehicleToCamera(const FrameState& fs, const Pose& pose, double a, double b, double y);
inline cv::Point2d Project(const Camera& cam, const cv::Point3d& p) {
  return {cam.cx + cam.f * p.x / p.z, cam.cy + cam.f * p.y / p.z};
}
// Clips a planar 3-D polygon to z >= kNearPlane and projects it; empty if nothing remains.
std::vector<cv::Point2d> ClipProject(const Camera& cam, const std::vector<cv::Point3d>& poly);
// Row of the horizon (camera pitch only; the road is flat and the camera does not roll).
inline double HorizonRow(const Camera& cam, const FrameState& fs) { return cam.cy - cam.f * std::tan(fs.pitch); }
// Depth along the ground for an image row below the horizon (m, large near the horizon).
double GroundDistanceOfRow(const Camera& cam, const FrameState& fs, double row);

// ---- vehicles ----
struct LaneChangePlan {
  double t0 = 0, duration = 0;
  int from = 0, to = 0;  // lane index: 0..2 same (left, centre, right), 3..4 opposite (inner, outer)
};
inline double LaneD(int lane) { return lane < 3 ? kSameLaneD[lane] : kOppositeLaneD[lane - 3]; }
const char* LaneName(int lane);

// A smooth speed change: the speed moves by dv (m/s) over [t0, t0 + duration] (cosine ease).
struct SpeedChange {
  double t0 = 0, duration = 1, dv = 0;
};

struct VehiclePlan {
  VehicleInfo info;
  std::vector<SpeedChange> speed_changes;
  double z0 = 0;      // along-road offset to the ego at t = 0 (m)
  double v = 0;       // signed mean speed along +s (m/s); negative on the opposite carriageway
  double amp = 0, period = 10, phase = 0;  // speed oscillation (m/s, s, rad)
  int lane0 = 1;
  int key_frame = -1;  // oncoming vehicles: the frame at which they are 45-75 m ahead (a window start)
  std::vector<LaneChangePlan> lane_changes;
  cv::Scalar colour, second_colour;  // body; truck cab / van trim
  // State at time t (s along road, d lateral, their rates, acceleration along the road).
  double S(double t, double s_ego0) const;
  double Speed(double t) const;
  double Accel(double t) const;
  double D(double t) const;
  double DRate(double t) const;
};

// A convex box part of a vehicle in its own frame (a right, b forward, y up; m).
enum class PartKind { kTyre, kBody, kCabin, kTrailer, kCab, kBox };
struct Part {
  PartKind kind;
  double a0, a1, b0, b1, y0, y1;
  cv::Scalar colour;
};
std::vector<Part> VehicleParts(const VehiclePlan& plan);

// Faces of a part, projected: index 0 rear (b0), 1 front (b1), 2 left (a0), 3 right (a1), 4 top.
struct ProjectedFace {
  int face = 0;
  std::array<cv::Point3d, 4> corners;  // camera space, (u, v) = (0,0), (1,0), (1,1), (0,1)
  std::vector<cv::Point2d> polygon;    // clipped and projected
  double shade = 1;
};
struct ProjectedPart {
  const Part* part = nullptr;
  double depth = 0;  // camera depth of its centre
  std::vector<ProjectedFace> faces;  // visible faces only
  std::vector<cv::Point2d> hull;     // silhouette (convex hull of the visible faces)
};
// Projects a vehicle's parts at time t; parts ordered for painting (far first; tyres first).
std::vector<ProjectedPart> ProjectVehicle(const Camera& cam, const FrameState& fs, const Pose& pose,
                                          const std::vector<Part>& parts);
Pose VehiclePose(const FrameState& fs, const VehiclePlan& plan, double s_ego0);

// ---- the plan of a whole scene ----
struct EgoPlan {
  double v0 = 25, amp = 0.6, period = 11, phase = 0;          // speed (m/s) and its oscillation
  double wander_amp = 0.12, wander_period = 6.5, wander_phase = 0;  // lateral drift in the lane (m)
  double weave_amp = 0.04, weave_period = 2.3, weave_phase = 0;
  double jitter_amp = 0.0015, jitter_period = 0.9, jitter_phase = 0;  // steering yaw jitter (rad)
  double pitch0 = 0.07, pitch_amp = 0.0014, pitch_period = 0.7, pitch_phase = 0;  // rad
  double bump_amp = 0.0009, bump_period = 0.31, bump_phase = 0;
  double S(double t) const;
  double Speed(double t) const;
  double D(double t) const;
  double DRate(double t) const;
};

struct ScenePlan {
  EgoPlan ego;
  SceneOptions options;
  Camera camera;
  std::vector<FrameState> frames;
  std::vector<VehiclePlan> vehicles;
  std::vector<std::vector<Part>> parts;  // per vehicle
  double s_ego0 = 0;
  // Cloud shadow: gain ramps from 1 down to min_gain over [dim0, dim1] frames, back over [rise0, rise1].
  int dim0 = 0, dim1 = 0, rise0 = 0, rise1 = 0;
  double min_gain = 1;
  // Road curvature kappa(s) = sum_k a_k sin(w_k s + p_k).
  std::array<double, 2> curv_a{}, curv_w{}, curv_p{};
  cv::Mat vignette;  // CV_8UC3, height x width: per-pixel gain * 255
};

ScenePlan PlanScene(const SceneOptions& options);

// The frame-state of time t (used by the planner for every frame).
FrameState MakeFrameState(const ScenePlan& plan, double t);

// Renders one frame. `id` (optional, CV_8UC1) receives the silhouette id buffer (vehicle index + 1,
// 255 for the hood, 0 elsewhere) drawn in the same far-to-near order without anti-aliasing.
void RenderFrame(const ScenePlan& plan, int frame, cv::Mat* bgr, cv::Mat* id);

// The far-to-near drawing order of the vehicles in a frame: opposite carriageway first, then ours.
std::vector<size_t> DrawOrder(const ScenePlan& plan, int frame);
// Fills the hood polygon (bottom of the frame), in image pixels.
std::vector<cv::Point2d> HoodPolygon(const Camera& cam);

}  // namespace trajcast::synth

#endif  // TRAJCAST_TOOLCHAIN_SYNTH_SYNTH_INTERNAL_H_
