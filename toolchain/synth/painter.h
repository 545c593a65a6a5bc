// Internal to trajcast_synth's renderer: palette, polygon filling and the Painter bound to one
// frame (render.cc draws the world, render_vehicle.cc the vehicles).
#ifndef TRAJCAST_TOOLCHAIN_SYNTH_PAINTER_H_
#define TRAJCAST_TOOLCHAIN_SYNTH_PAINTER_H_

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "toolchain/synth/synth_internal.h"

namespace trajcast::synth::painter {


inline constexpr int kShift = 4;
inline constexpr double kSub = 16.0;

const cv::Scalar kSkyTop(222, 165, 112), kSkyHorizon(236, 226, 216), kHaze(214, 208, 202);
const cv::Scalar kGrassNear(62, 118, 96), kGrassFar(88, 132, 118);
const cv::Scalar kAsphalt(104, 102, 102), kShoulder(120, 120, 118);
const cv::Scalar kWhitePaint(226, 228, 228), kYellowPaint(40, 178, 214);
const cv::Scalar kGlass(52, 44, 40), kGlassLight(96, 88, 82), kTyre(22, 22, 24), kDark(44, 44, 46);
const cv::Scalar kPlate(226, 228, 230), kRed(36, 36, 168), kRedBright(70, 70, 255), kHeadlight(222, 240, 248);

inline cv::Scalar Mix(const cv::Scalar& a, const cv::Scalar& b, double w) { return a * (1 - w) + b * w; }
inline double HazeWeight(double z) { return std::clamp(1 - std::exp(-std::max(0.0, z) / 900.0), 0.0, 0.85); }

inline std::vector<cv::Point> ToFixed(const std::vector<cv::Point2d>& poly) {
  std::vector<cv::Point> out;
  out.reserve(poly.size());
  for (const auto& p : poly) {
    out.emplace_back(static_cast<int>(std::lround(p.x * kSub)), static_cast<int>(std::lround(p.y * kSub)));
  }
  return out;
}

inline void Fill(cv::Mat& img, const std::vector<cv::Point2d>& poly, const cv::Scalar& colour, bool convex = true) {
  if (poly.size() < 3) return;
  const std::vector<cv::Point> pts = ToFixed(poly);
  if (convex) {
    cv::fillConvexPoly(img, pts, colour, cv::LINE_AA, kShift);
  } else {
    const cv::Point* p = pts.data();
    const int n = static_cast<int>(pts.size());
    cv::fillPoly(img, &p, &n, 1, colour, cv::LINE_AA, kShift);
  }
}

inline cv::Rect2d Bounds(const std::vector<cv::Point2d>& poly) {
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const auto& p : poly) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

// Multiplies the pixels under a polygon by `factor` (soft shadows), anti-aliased.
inline void Darken(cv::Mat& img, const std::vector<cv::Point2d>& poly, double factor) {
  if (poly.size() < 3) return;
  const cv::Rect2d b = Bounds(poly);
  cv::Rect roi(static_cast<int>(std::floor(b.x)) - 1, static_cast<int>(std::floor(b.y)) - 1,
               static_cast<int>(std::ceil(b.width)) + 3, static_cast<int>(std::ceil(b.height)) + 3);
  roi &= cv::Rect(0, 0, img.cols, img.rows);
  if (roi.area() <= 0) return;
  cv::Mat mask(roi.size(), CV_8UC1, cv::Scalar(0));
  std::vector<cv::Point2d> local;
  for (const auto& p : poly) local.emplace_back(p.x - roi.x, p.y - roi.y);
  Fill(mask, local, cv::Scalar(255));
  cv::GaussianBlur(mask, mask, cv::Size(5, 5), 1.2);
  for (int y = 0; y < roi.height; ++y) {
    cv::Vec3b* row = img.ptr<cv::Vec3b>(roi.y + y) + roi.x;
    const uint8_t* m = mask.ptr<uint8_t>(y);
    for (int x = 0; x < roi.width; ++x) {
      if (!m[x]) continue;
      const double k = 1 - (1 - factor) * m[x] / 255.0;
      for (int c = 0; c < 3; ++c) row[x][c] = cv::saturate_cast<uint8_t>(row[x][c] * k);
    }
  }
}

// A helper bound to one frame: road-plane and vehicle-frame polygons to pixels.
class Painter {
 public:
  Painter(const ScenePlan& plan, int frame, cv::Mat* img, cv::Mat* id)
      : plan_(plan), cam_(plan.camera), fs_(plan.frames[static_cast<size_t>(frame)]), img_(img), id_(id) {}

  const FrameState& fs() const { return fs_; }

  // A band of the road plane between lateral offsets d0 < d1, from z0 to z1 (geometric samples).
  std::vector<cv::Point2d> Band(double d0, double d1, double z0, double z1, int samples) const {
    std::vector<cv::Point3d> pts;
    for (int i = 0; i <= samples; ++i) pts.push_back(RoadToCamera(fs_, ZAt(z0, z1, i, samples), d0, 0));
    for (int i = samples; i >= 0; --i) pts.push_back(RoadToCamera(fs_, ZAt(z0, z1, i, samples), d1, 0));
    return ClipProject(cam_, pts);
  }
  static double ZAt(double z0, double z1, int i, int n) {
    return z0 * std::pow(z1 / z0, static_cast<double>(i) / n);
  }
  // A quad on the road plane.
  std::vector<cv::Point2d> RoadQuad(double za, double zb, double d0, double d1, double height = 0) const {
    return ClipProject(cam_, {RoadToCamera(fs_, za, d0, height), RoadToCamera(fs_, za, d1, height),
                              RoadToCamera(fs_, zb, d1, height), RoadToCamera(fs_, zb, d0, height)});
  }
  // A vertical polygon across the road (constant z): points (d, height).
  std::vector<cv::Point2d> Upright(double z, const std::vector<cv::Point2d>& dy) const {
    std::vector<cv::Point3d> pts;
    for (const auto& p : dy) pts.push_back(RoadToCamera(fs_, z, p.x, p.y));
    return ClipProject(cam_, pts);
  }
  // A polygon in a vehicle's frame: points (a, b, y).
  std::vector<cv::Point2d> InVehicle(const Pose& pose, const std::vector<cv::Point3d>& abys) const {
    std::vector<cv::Point3d> pts;
    for (const auto& p : abys) pts.push_back(VehicleToCamera(fs_, pose, p.x, p.y, p.z));
    return ClipProject(cam_, pts);
  }

  void Paint(const std::vector<cv::Point2d>& poly, const cv::Scalar& colour, bool convex = true) const {
    if (img_) Fill(*img_, poly, colour, convex);
  }

  void DrawSky() const;
  void DrawGround() const;
  void DrawRoad() const;
  void DrawRoadside() const;
  void DrawVehicle(size_t index) const;
  void DrawHood() const;

 private:
  void VehicleDetails(const VehiclePlan& v, const Pose& pose, const ProjectedPart& pp, const ProjectedFace& face,
                      double haze, bool braking) const;

  const ScenePlan& plan_;
  const Camera& cam_;
  const FrameState& fs_;
  cv::Mat* img_;
  cv::Mat* id_;
};

}  // namespace trajcast::synth::painter

#endif  // TRAJCAST_TOOLCHAIN_SYNTH_PAINTER_H_
