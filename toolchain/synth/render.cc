// The renderer: sky, hills, ground, road and markings, roadside trees and posts, vehicles far to
// near with their details and shadows, the ego's hood; then the cloud-shadow gain, vignette, a
// slight blur and Gaussian sensor noise. Polygons are clipped at the camera's near plane and
// filled with OpenCV (anti-aliased, 4 bits of subpixel precision).
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "toolchain/synth/synth_internal.h"

namespace trajcast::synth {
namespace {

constexpr int kShift = 4;
constexpr double kSub = 16.0;

const cv::Scalar kSkyTop(222, 165, 112), kSkyHorizon(236, 226, 216), kHaze(214, 208, 202);
const cv::Scalar kGrassNear(62, 118, 96), kGrassFar(88, 132, 118);
const cv::Scalar kAsphalt(104, 102, 102), kShoulder(120, 120, 118);
const cv::Scalar kWhitePaint(226, 228, 228), kYellowPaint(40, 178, 214);
const cv::Scalar kGlass(52, 44, 40), kGlassLight(96, 88, 82), kTyre(22, 22, 24), kDark(44, 44, 46);
const cv::Scalar kPlate(226, 228, 230), kRed(36, 36, 168), kRedBright(70, 70, 255), kHeadlight(222, 240, 248);

cv::Scalar Mix(const cv::Scalar& a, const cv::Scalar& b, double w) { return a * (1 - w) + b * w; }
double HazeWeight(double z) { return std::clamp(1 - std::exp(-std::max(0.0, z) / 900.0), 0.0, 0.85); }

std::vector<cv::Point> ToFixed(const std::vector<cv::Point2d>& poly) {
  std::vector<cv::Point> out;
  out.reserve(poly.size());
  for (const auto& p : poly) {
    out.emplace_back(static_cast<int>(std::lround(p.x * kSub)), static_cast<int>(std::lround(p.y * kSub)));
  }
  return out;
}

void Fill(cv::Mat& img, const std::vector<cv::Point2d>& poly, const cv::Scalar& colour, bool convex = true) {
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

cv::Rect2d Bounds(const std::vector<cv::Point2d>& poly) {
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
void Darken(cv::Mat& img, const std::vector<cv::Point2d>& poly, double factor) {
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

void Painter::DrawSky() const {
  cv::Mat& img = *img_;
  const double horizon = HorizonRow(cam_, fs_);
  for (int y = 0; y < img.rows; ++y) {
    cv::Scalar c;
    if (y < horizon) {
      const double w = std::pow(std::clamp(y / std::max(1.0, horizon), 0.0, 1.0), 1.6);
      c = Mix(kSkyTop, kSkyHorizon, w);
    } else {
      // Ground rows: near grass to far (hazy) grass by ground distance; the haze pass adds the rest.
      const double z = GroundDistanceOfRow(cam_, fs_, y + 0.5);
      c = Mix(kGrassNear, kGrassFar, std::clamp(z / 200.0, 0.0, 1.0));
    }
    img.row(y).setTo(c);
  }
  // Clouds: white blobs fixed in world bearing, so they drift as the road turns.
  const uint64_t seed = plan_.options.seed;
  for (int k = 0; k < 9; ++k) {
    const double bearing = Hash01(seed, k, 11) * 2 * kPi - kPi;
    const double elev = 0.05 + 0.22 * Hash01(seed, k, 12);
    double rel = bearing - fs_.heading;
    rel = std::remainder(rel, 2 * kPi);
    if (std::abs(rel) > 1.1) continue;
    const double u = cam_.cx + cam_.f * std::tan(rel);
    const double v = horizon - cam_.f * std::tan(elev);
    const double rx = cam_.f * (0.06 + 0.1 * Hash01(seed, k, 13)), ry = rx * (0.22 + 0.12 * Hash01(seed, k, 14));
    for (int b = 0; b < 5; ++b) {
      const double ox = (Hash01(seed, k * 7 + b, 15) - 0.5) * 1.6 * rx, oy = (Hash01(seed, k * 7 + b, 16) - 0.6) * ry;
      const double s = 0.45 + 0.5 * Hash01(seed, k * 7 + b, 17);
      std::vector<cv::Point2d> blob;
      for (int i = 0; i < 24; ++i) {
        const double a = 2 * kPi * i / 24;
        blob.emplace_back(u + ox + s * rx * std::cos(a), v + oy + s * ry * std::sin(a));
      }
      Paint(blob, Mix(cv::Scalar(246, 246, 246), kSkyHorizon, 0.25 * b / 4.0));
    }
  }
  // Two ranges of hills on the horizon, heights a function of world bearing.
  for (int layer = 0; layer < 2; ++layer) {
    std::vector<cv::Point2d> hill;
    const double step = std::max(4.0, img.cols / 160.0);
    hill.emplace_back(-2, horizon + 1);
    for (double x = -2; x <= img.cols + step; x += step) {
      const double bearing = fs_.heading + std::atan((x - cam_.cx) / cam_.f);
      double elev = 0;
      for (int k = 1; k <= 4; ++k) {
        elev += std::sin(bearing * (3.0 * k + layer * 2.0) + 6.28 * Hash01(seed, k, 20 + static_cast<uint64_t>(layer))) / k;
      }
      elev = (layer == 0 ? 0.018 : 0.009) * (1.3 + elev);
      hill.emplace_back(x, horizon - cam_.f * std::max(0.0, elev));
    }
    hill.emplace_back(img.cols + step, horizon + 1);
    Paint(hill, layer == 0 ? cv::Scalar(168, 160, 146) : cv::Scalar(128, 138, 118), false);
  }
}

void Painter::DrawGround() const {
  // Grass patches on the verges and the median, fixed to the road so they flow past.
  const uint64_t seed = plan_.options.seed;
  const double step = 6.0;
  const long first = static_cast<long>(std::floor((fs_.s_ego - 5) / step));
  const long last = static_cast<long>(std::floor((fs_.s_ego + 220) / step));
  for (long n = last; n >= first; --n) {
    for (int area = 0; area < 3; ++area) {
      const double h = Hash01(seed, n, 30 + static_cast<uint64_t>(area));
      const double s = static_cast<double>(n) * step + step * Hash01(seed, n, 33 + static_cast<uint64_t>(area));
      const double z = s - fs_.s_ego;
      if (z < 1) continue;
      double d = 0, len = 2 + 5 * h, wid = 1 + 3 * Hash01(seed, n, 36 + static_cast<uint64_t>(area));
      if (area == 0) d = 9 + 30 * Hash01(seed, n, 39);
      if (area == 1) d = -20 - 40 * Hash01(seed, n, 40);
      if (area == 2) {
        d = -9.5 + 3 * Hash01(seed, n, 41);
        wid = std::min(wid, 1.0);
      }
      const double k = 0.82 + 0.3 * Hash01(seed, n, 42 + static_cast<uint64_t>(area));
      const cv::Scalar c = Mix(kGrassNear, kGrassFar, std::clamp(z / 200.0, 0.0, 1.0)) * k;
      Paint(RoadQuad(z, z + len, d - wid / 2, d + wid / 2), c);
    }
  }
}

void Painter::DrawRoad() const {
  const uint64_t seed = plan_.options.seed;
  const double zfar = 850;
  Paint(Band(kOppAsphaltLeft, kOppAsphaltRight, 1, zfar, 90), kAsphalt, false);
  Paint(Band(kSameAsphaltLeft, kSameAsphaltRight, 1, zfar, 90), kAsphalt, false);
  Paint(Band(kSameRightEdge + 0.1, kSameAsphaltRight, 1, zfar, 90), kShoulder, false);
  Paint(Band(kOppAsphaltLeft, kOppLeftEdge - 0.1, 1, zfar, 90), kShoulder, false);
  // Worn wheel tracks (slightly darker) in every lane.
  for (double lane : {-3.6, 0.0, 3.6, -12.4, -16.0}) {
    for (double side : {-0.85, 0.85}) {
      Paint(Band(lane + side - 0.22, lane + side + 0.22, 1, 400, 60), kAsphalt * 0.965, false);
    }
  }
  // Repair patches and tar seams, fixed to the road.
  const double step = 9.0;
  const long first = static_cast<long>(std::floor((fs_.s_ego - 2) / step));
  const long last = static_cast<long>(std::floor((fs_.s_ego + 160) / step));
  for (long n = last; n >= first; --n) {
    const double s = static_cast<double>(n) * step + step * Hash01(seed, n, 50);
    const double z = s - fs_.s_ego;
    if (z < 1) continue;
    const double h = Hash01(seed, n, 51);
    if (h < 0.35) {
      const double d = -5.5 + 13 * Hash01(seed, n, 52), wid = 0.6 + 2 * Hash01(seed, n, 53);
      Paint(RoadQuad(z, z + 0.8 + 3 * h, d, d + wid), kAsphalt * (0.88 + 0.2 * Hash01(seed, n, 54)));
    } else if (h < 0.6) {
      Paint(RoadQuad(z, z + 0.08, -5.6, 5.4), kAsphalt * 0.72);
    } else if (h < 0.75) {
      const double d = -18 + 7 * Hash01(seed, n, 55);
      Paint(RoadQuad(z, z + 1 + 2 * h, d, d + 1.2), kAsphalt * 0.9);
    }
  }
  // Solid edge lines (yellow on the left of each carriageway, white on the right).
  const double lw = 0.15;
  Paint(Band(kSameLeftEdge - lw / 2, kSameLeftEdge + lw / 2, 1, 500, 80), kYellowPaint, false);
  Paint(Band(kSameRightEdge - lw / 2, kSameRightEdge + lw / 2, 1, 500, 80), kWhitePaint, false);
  Paint(Band(kOppRightEdge - lw / 2, kOppRightEdge + lw / 2, 1, 500, 80), kYellowPaint, false);
  Paint(Band(kOppLeftEdge - lw / 2, kOppLeftEdge + lw / 2, 1, 500, 80), kWhitePaint, false);
  // Dashed lane lines: 3 m dash, 9 m gap, painted at fixed s so they flow past.
  const long d0 = static_cast<long>(std::floor((fs_.s_ego - 4) / 12.0));
  const long d1 = static_cast<long>(std::floor((fs_.s_ego + 260) / 12.0));
  for (long n = d1; n >= d0; --n) {
    const double za = static_cast<double>(n) * 12.0 - fs_.s_ego, zb = za + 3.0;
    if (zb < 0.6) continue;
    const double fade = std::clamp((za - 120) / 140, 0.0, 0.8);  // far dashes merge into the asphalt
    const cv::Scalar c = Mix(kWhitePaint, kAsphalt, fade);
    for (double d : {-1.8, 1.8, kOppLaneLine}) Paint(RoadQuad(std::max(za, 0.6), zb, d - lw / 2, d + lw / 2), c);
  }
}

void Painter::DrawRoadside() const {
  const uint64_t seed = plan_.options.seed;
  struct Item {
    double z, d;
    int kind;  // 0 tree, 1 post
    long n;
  };
  std::vector<Item> items;
  const double tree_step = 13.0;
  for (long n = static_cast<long>(std::floor((fs_.s_ego - 10) / tree_step));
       n <= static_cast<long>(std::floor((fs_.s_ego + 420) / tree_step)); ++n) {
    for (int side = 0; side < 2; ++side) {
      const uint64_t salt = 60 + static_cast<uint64_t>(side) * 10;
      if (Hash01(seed, n, salt) > 0.55) continue;
      const double s = static_cast<double>(n) * tree_step + 9 * Hash01(seed, n, salt + 1);
      const double d = side == 0 ? 11 + 22 * Hash01(seed, n, salt + 2) : -23 - 25 * Hash01(seed, n, salt + 2);
      items.push_back({s - fs_.s_ego, d, 0, n * 2 + side});
    }
  }
  for (long n = static_cast<long>(std::floor((fs_.s_ego - 5) / 50.0));
       n <= static_cast<long>(std::floor((fs_.s_ego + 220) / 50.0)); ++n) {
    items.push_back({static_cast<double>(n) * 50.0 - fs_.s_ego, 8.6, 1, n});
  }
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.z > b.z; });
  for (const Item& it : items) {
    if (it.z < 0.7) continue;
    const double haze = HazeWeight(it.z);
    if (it.kind == 1) {
      const double w = 0.06;
      Paint(Upright(it.z, {{it.d - w, 0}, {it.d + w, 0}, {it.d + w, 1.1}, {it.d - w, 1.1}}),
            Mix(cv::Scalar(215, 218, 220), kHaze, haze));
      Paint(Upright(it.z - 0.01, {{it.d - w, 0.9}, {it.d + w, 0.9}, {it.d + w, 1.02}, {it.d - w, 1.02}}),
            Mix(cv::Scalar(30, 120, 230), kHaze, haze));
      continue;
    }
    const double h = 5 + 7 * Hash01(seed, it.n, 80), r = 1.4 + 2.2 * Hash01(seed, it.n, 81);
    const double tw = 0.15 + 0.1 * Hash01(seed, it.n, 82);
    Paint(Upright(it.z, {{it.d - tw, 0}, {it.d + tw, 0}, {it.d + tw, 0.5 * h}, {it.d - tw, 0.5 * h}}),
          Mix(cv::Scalar(38, 56, 72), kHaze, haze));
    const double k = 0.75 + 0.45 * Hash01(seed, it.n, 83);
    const cv::Scalar crown = Mix(cv::Scalar(44, 92, 56) * k, kHaze, haze);
    for (int blob = 0; blob < 3; ++blob) {
      const double ox = (blob - 1) * 0.45 * r, oy = blob == 1 ? 0.25 * h : 0;
      const double br = r * (blob == 1 ? 1.0 : 0.75), bh = (h * 0.62 - oy) * 0.55 + 0.5;
      std::vector<cv::Point2d> dy;
      for (int i = 0; i < 16; ++i) {
        const double a = 2 * kPi * i / 16;
        dy.emplace_back(it.d + ox + br * std::cos(a), 0.62 * h + oy * 0.3 + bh * std::sin(a));
      }
      Paint(Upright(it.z + 0.02 * blob, dy), blob == 1 ? crown * 1.08 : crown);
    }
  }
}

void Painter::VehicleDetails(const VehiclePlan& v, const Pose& pose, const ProjectedPart& pp, const ProjectedFace& face,
                             double haze, bool braking) const {
  const Part& p = *pp.part;
  const double W = v.info.width_m, L = v.info.length_m;
  auto H = [&](const cv::Scalar& c) { return Mix(c, kHaze, haze); };
  const double eps = 0.005;
  // Rectangles on the rear (b = b0) or front (b = b1) face, in (a, y).
  auto rear = [&](double a0, double a1, double y0, double y1, const cv::Scalar& c) {
    Paint(InVehicle(pose, {{a0, p.b0 - eps, y0}, {a1, p.b0 - eps, y0}, {a1, p.b0 - eps, y1}, {a0, p.b0 - eps, y1}}), H(c));
  };
  auto front = [&](double a0, double a1, double y0, double y1, const cv::Scalar& c) {
    Paint(InVehicle(pose, {{a0, p.b1 + eps, y0}, {a1, p.b1 + eps, y0}, {a1, p.b1 + eps, y1}, {a0, p.b1 + eps, y1}}), H(c));
  };
  // Rectangles and discs on a side face (a = a0 or a1), in (b, y).
  const double side_a = face.face == 2 ? p.a0 - eps : p.a1 + eps;
  auto side = [&](double b0, double b1, double y0, double y1, const cv::Scalar& c) {
    Paint(InVehicle(pose, {{side_a, b0, y0}, {side_a, b1, y0}, {side_a, b1, y1}, {side_a, b0, y1}}), H(c));
  };
  auto disc = [&](double b, double y, double r, const cv::Scalar& c) {
    std::vector<cv::Point3d> pts;
    for (int i = 0; i < 16; ++i) {
      const double a = 2 * kPi * i / 16;
      pts.emplace_back(side_a, b + r * std::cos(a), y + r * std::sin(a));
    }
    Paint(InVehicle(pose, pts), H(c));
  };
  const cv::Scalar body = p.colour;
  const cv::Scalar tail = braking ? kRedBright : kRed;
  auto plate = [&](bool at_rear, double y0) {
    auto f = [&](double a0, double a1, double ya, double yb, const cv::Scalar& c) {
      if (at_rear) {
        rear(a0, a1, ya, yb, c);
      } else {
        front(a0, a1, ya, yb, c);
      }
    };
    f(-0.26, 0.26, y0, y0 + 0.12, kPlate);
    for (int i = 0; i < 6; ++i) {
      const double a = -0.22 + 0.075 * i;
      f(a, a + 0.045, y0 + 0.025, y0 + 0.095, kDark);
    }
  };
  const bool is_side = face.face == 2 || face.face == 3;
  switch (p.kind) {
    case PartKind::kTyre:
      if (is_side) disc(0.5 * (p.b0 + p.b1), 0.5 * p.y1, 0.25 * p.y1, cv::Scalar(120, 120, 124));
      break;
    case PartKind::kBody:
      if (v.info.cls == VehicleClass::kCar) {
        const double c0 = p.y0, hh = p.y1 - p.y0;
        if (face.face == 0) {
          rear(-W / 2, W / 2, c0, c0 + 0.3 * hh, body * 0.72);
          rear(-W / 2, W / 2, c0, c0 + 0.07, kDark);
          rear(-W / 2 + 0.03, -W / 2 + 0.38, c0 + 0.5 * hh, c0 + 0.88 * hh, tail);
          rear(W / 2 - 0.38, W / 2 - 0.03, c0 + 0.5 * hh, c0 + 0.88 * hh, tail);
          rear(-W / 2 + 0.08, -W / 2 + 0.2, c0 + 0.6 * hh, c0 + 0.8 * hh, braking ? cv::Scalar(150, 150, 255) : kRed * 1.3);
          rear(W / 2 - 0.2, W / 2 - 0.08, c0 + 0.6 * hh, c0 + 0.8 * hh, braking ? cv::Scalar(150, 150, 255) : kRed * 1.3);
          rear(-W / 2 + 0.38, W / 2 - 0.38, c0 + 0.9 * hh, c0 + 0.93 * hh, body * 0.6);
          plate(true, c0 + 0.3 * hh);
        } else if (face.face == 1) {
          front(-W / 2, W / 2, c0, c0 + 0.25 * hh, kDark);
          front(-0.38, 0.38, c0 + 0.28 * hh, c0 + 0.6 * hh, kDark * 0.8);
          front(-W / 2 + 0.05, -W / 2 + 0.42, c0 + 0.6 * hh, c0 + 0.85 * hh, kHeadlight);
          front(W / 2 - 0.42, W / 2 - 0.05, c0 + 0.6 * hh, c0 + 0.85 * hh, kHeadlight);
          plate(false, c0 + 0.08 * hh);
        } else if (is_side) {
          side(-L / 2, L / 2, p.y0, p.y0 + 0.12, kDark);
          side(-0.1, -0.08, p.y0 + 0.1, p.y1 - 0.03, body * 0.55);
          side(0.95, 0.97, p.y0 + 0.1, p.y1 - 0.03, body * 0.55);
          for (double b : {-L / 2 + 0.85, L / 2 - 0.9}) {
            disc(b, 0.31, 0.36, kDark * 0.5);
            disc(b, 0.31, 0.3, kTyre);
            disc(b, 0.31, 0.17, cv::Scalar(150, 150, 154));
          }
          side(-L / 2, -L / 2 + 0.12, p.y0 + 0.5 * (p.y1 - p.y0), p.y1 - 0.05, face.face == 2 ? tail : tail);
          side(L / 2 - 0.12, L / 2, p.y0 + 0.55 * (p.y1 - p.y0), p.y1 - 0.06, kHeadlight);
        }
      } else {  // van bonnet
        if (face.face == 1) {
          front(-0.5, 0.5, p.y0 + 0.2, p.y1 - 0.12, kDark * 0.8);
          front(-W / 2 + 0.05, -W / 2 + 0.4, p.y1 - 0.3, p.y1 - 0.1, kHeadlight);
          front(W / 2 - 0.4, W / 2 - 0.05, p.y1 - 0.3, p.y1 - 0.1, kHeadlight);
          front(-W / 2, W / 2, p.y0, p.y0 + 0.18, kDark);
          plate(false, p.y0 + 0.22);
        } else if (is_side) {
          for (double b : {L / 2 - 0.95}) {
            disc(b, 0.34, 0.4, kDark * 0.5);
            disc(b, 0.34, 0.33, kTyre);
            disc(b, 0.34, 0.18, cv::Scalar(150, 150, 154));
          }
        }
      }
      break;
    case PartKind::kCabin:
      if (face.face == 0) {
        rear(p.a0 + 0.06, p.a1 - 0.06, p.y0 + 0.05, p.y1 - 0.07, kGlass);
        rear(p.a0 + 0.1, p.a1 - 0.3, p.y0 + 0.3 * (p.y1 - p.y0), p.y1 - 0.1, kGlassLight);
        if (braking) rear(-0.15, 0.15, p.y1 - 0.06, p.y1 - 0.02, kRedBright);
      } else if (face.face == 1) {
        front(p.a0 + 0.05, p.a1 - 0.05, p.y0 + 0.04, p.y1 - 0.05, kGlass);
        front(p.a0 + 0.3, p.a1 - 0.1, p.y0 + 0.35 * (p.y1 - p.y0), p.y1 - 0.08, kGlassLight);
      } else if (is_side) {
        side(p.b0 + 0.12, p.b1 - 0.1, p.y0 + 0.05, p.y1 - 0.08, kGlass);
        side(0.5 * (p.b0 + p.b1) - 0.05, 0.5 * (p.b0 + p.b1) + 0.05, p.y0, p.y1, body * 0.5);
      }
      break;
    case PartKind::kBox: {
      if (v.info.cls != VehicleClass::kVan) break;  // the truck's underride bar has no details
      const double top = p.y1;
      if (face.face == 0) {
        rear(-W / 2 + 0.12, -0.05, top - 0.85, top - 0.22, kGlass);
        rear(0.05, W / 2 - 0.12, top - 0.85, top - 0.22, kGlass);
        rear(-0.012, 0.012, p.y0 + 0.2, top - 0.05, body * 0.45);
        rear(-W / 2 + 0.02, -W / 2 + 0.14, p.y0 + 0.35, p.y0 + 0.95, tail);
        rear(W / 2 - 0.14, W / 2 - 0.02, p.y0 + 0.35, p.y0 + 0.95, tail);
        rear(-W / 2, W / 2, p.y0, p.y0 + 0.2, kDark);
        plate(true, p.y0 + 0.24);
        if (braking) rear(-0.18, 0.18, top - 0.12, top - 0.05, kRedBright);
      } else if (face.face == 1) {
        front(-W / 2 + 0.08, W / 2 - 0.08, 1.15, top - 0.12, kGlass);
        front(-W / 2 + 0.4, W / 2 - 0.1, 1.5, top - 0.15, kGlassLight);
      } else if (is_side) {
        side(p.b1 - 1.1, p.b1 - 0.1, 1.2, top - 0.25, kGlass);
        side(-L / 2, p.b1, p.y0, p.y0 + 0.12, kDark);
        disc(-L / 2 + 0.9, 0.34, 0.4, kDark * 0.5);
        disc(-L / 2 + 0.9, 0.34, 0.33, kTyre);
        disc(-L / 2 + 0.9, 0.34, 0.18, cv::Scalar(150, 150, 154));
      }
      break;
    }
    case PartKind::kTrailer: {
      if (face.face == 0) {
        const double y0 = p.y0, y1 = p.y1;
        rear(-W / 2, W / 2, y0, y0 + 0.12, body * 0.5);
        rear(-W / 2, -W / 2 + 0.06, y0, y1, body * 0.62);
        rear(W / 2 - 0.06, W / 2, y0, y1, body * 0.62);
        rear(-W / 2, W / 2, y1 - 0.08, y1, body * 0.62);
        rear(-0.015, 0.015, y0 + 0.1, y1 - 0.08, body * 0.45);
        for (double a : {-0.55, 0.55}) rear(a - 0.02, a + 0.02, y0 + 0.15, y1 - 0.15, body * 0.55);  // locking bars
        for (double y : {y0 + 0.5, y1 - 0.6}) {
          rear(-W / 2 + 0.06, -W / 2 + 0.18, y, y + 0.12, kDark);
          rear(W / 2 - 0.18, W / 2 - 0.06, y, y + 0.12, kDark);
        }
        rear(-W / 2 + 0.1, -W / 2 + 0.45, y0 + 0.14, y0 + 0.3, tail);
        rear(W / 2 - 0.45, W / 2 - 0.1, y0 + 0.14, y0 + 0.3, tail);
        rear(-0.9, 0.9, y1 - 0.75, y1 - 0.55, v.second_colour);  // company stripe
        plate(true, y0 + 0.14);
      } else if (is_side) {
        side(p.b0 + 0.3, p.b1 - 0.3, p.y1 - 0.75, p.y1 - 0.55, v.second_colour);
        side(p.b0, p.b1, p.y0, p.y0 + 0.15, body * 0.5);
        for (double b : {-L / 2 + 1.3, -L / 2 + 2.45}) {
          disc(b, 0.5, 0.5, kTyre);
          disc(b, 0.5, 0.26, cv::Scalar(140, 140, 144));
        }
      }
      break;
    }
    case PartKind::kCab: {
      if (face.face == 1) {
        front(-W / 2 + 0.1, W / 2 - 0.1, p.y1 - 1.05, p.y1 - 0.15, kGlass);
        front(-W / 2 + 0.5, W / 2 - 0.15, p.y1 - 0.85, p.y1 - 0.2, kGlassLight);
        front(-0.7, 0.7, p.y0 + 0.45, p.y1 - 1.25, kDark);
        for (double y = p.y0 + 0.55; y < p.y1 - 1.3; y += 0.14) front(-0.68, 0.68, y, y + 0.04, kDark * 1.8);
        front(-W / 2 + 0.08, -W / 2 + 0.45, p.y0 + 0.3, p.y0 + 0.5, kHeadlight);
        front(W / 2 - 0.45, W / 2 - 0.08, p.y0 + 0.3, p.y0 + 0.5, kHeadlight);
        front(-W / 2, W / 2, p.y0, p.y0 + 0.25, kDark);
      } else if (is_side) {
        side(p.b1 - 1.0, p.b1 - 0.15, p.y1 - 1.0, p.y1 - 0.2, kGlass);
        disc(L / 2 - 1.3, 0.5, 0.5, kTyre);
        disc(L / 2 - 1.3, 0.5, 0.26, cv::Scalar(140, 140, 144));
      } else if (face.face == 0) {
        rear(-W / 2, W / 2, p.y0, p.y1, body * 0.5);
      }
      break;
    }
  }
}

void Painter::DrawVehicle(size_t index) const {
  const VehiclePlan& v = plan_.vehicles[index];
  const Pose pose = VehiclePose(fs_, v, plan_.s_ego0);
  const double depth = VehicleToCamera(fs_, pose, 0, 0, 0.8).z;
  if (depth > kMaxVehicleDepth) return;
  const std::vector<ProjectedPart> parts = ProjectVehicle(cam_, fs_, pose, plan_.parts[index]);
  if (parts.empty()) return;
  // Far vehicles fade in from the haze rather than pop up.
  const double fade = std::clamp((depth - kFadeDepth) / (kMaxVehicleDepth - kFadeDepth), 0.0, 1.0);
  if (id_) {
    const auto value = cv::Scalar(static_cast<double>(index + 1));
    for (const ProjectedPart& pp : parts) {
      if (pp.hull.size() < 3) continue;
      const std::vector<cv::Point> pts = ToFixed(pp.hull);
      cv::fillConvexPoly(*id_, pts, value, cv::LINE_8, kShift);
    }
  }
  if (!img_) return;
  // The shadow under the vehicle (sun high, slightly ahead).
  const double L = v.info.length_m, W = v.info.width_m;
  Darken(*img_, InVehicle(pose, {{-W / 2 - 0.15, -L / 2 - 0.35, 0.01}, {W / 2 + 0.15, -L / 2 - 0.35, 0.01},
                                 {W / 2 + 0.15, L / 2 + 0.1, 0.01}, {-W / 2 - 0.15, L / 2 + 0.1, 0.01}}),
         0.45);
  const bool braking = v.Accel(fs_.t) < -0.35 && !v.info.opposite;
  for (const ProjectedPart& pp : parts) {
    const double haze = std::max(HazeWeight(pp.depth), fade);
    for (const ProjectedFace& face : pp.faces) {
      Paint(face.polygon, Mix(pp.part->colour * face.shade, kHaze, haze));
      const cv::Rect2d b = Bounds(face.polygon);
      if (b.width >= 5 && b.height >= 4) VehicleDetails(v, pose, pp, face, haze, braking);
    }
  }
}

void Painter::DrawHood() const {
  const std::vector<cv::Point2d> hood = HoodPolygon(cam_);
  if (id_) {
    const std::vector<cv::Point> pts = ToFixed(hood);
    const cv::Point* p = pts.data();
    const int n = static_cast<int>(pts.size());
    cv::fillPoly(*id_, &p, &n, 1, cv::Scalar(255), cv::LINE_8, kShift);
  }
  if (!img_) return;
  Paint(hood, cv::Scalar(34, 34, 38), false);
  // A faint reflection of the sky along the hood's edge.
  std::vector<cv::Point2d> shine;
  const double H = cam_.height, W = cam_.width;
  for (int i = 0; i <= 32; ++i) {
    const double x = W * (0.2 + 0.6 * i / 32.0), u = (x - W / 2) / (W / 2);
    shine.emplace_back(x, H - H * (0.05 + 0.028 * (1 - u * u)) + 2);
  }
  for (int i = 32; i >= 0; --i) {
    const double x = W * (0.2 + 0.6 * i / 32.0), u = (x - W / 2) / (W / 2);
    shine.emplace_back(x, H - H * (0.042 + 0.022 * (1 - u * u)));
  }
  Paint(shine, cv::Scalar(70, 68, 66), false);
}

}  // namespace

std::vector<cv::Point2d> HoodPolygon(const Camera& cam) {
  std::vector<cv::Point2d> hood;
  const double H = cam.height, W = cam.width;
  hood.emplace_back(-1, H + 1);
  for (int i = 0; i <= 40; ++i) {
    const double x = W * i / 40.0, u = (x - W / 2) / (W / 2);
    hood.emplace_back(x, H - H * (0.05 + 0.03 * (1 - u * u)));
  }
  hood.emplace_back(W + 1, H + 1);
  return hood;
}

std::vector<size_t> DrawOrder(const ScenePlan& plan, int frame) {
  const FrameState& fs = plan.frames[static_cast<size_t>(frame)];
  std::vector<std::pair<double, size_t>> opposite, same;
  for (size_t i = 0; i < plan.vehicles.size(); ++i) {
    const Pose pose = VehiclePose(fs, plan.vehicles[i], plan.s_ego0);
    const double depth = VehicleToCamera(fs, pose, 0, 0, 0.8).z;
    (plan.vehicles[i].info.opposite ? opposite : same).emplace_back(depth, i);
  }
  auto far_first = [](const std::pair<double, size_t>& a, const std::pair<double, size_t>& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  };
  std::sort(opposite.begin(), opposite.end(), far_first);
  std::sort(same.begin(), same.end(), far_first);
  std::vector<size_t> order;
  for (const auto& p : opposite) order.push_back(p.second);
  for (const auto& p : same) order.push_back(p.second);
  return order;
}

void RenderFrame(const ScenePlan& plan, int frame, cv::Mat* bgr, cv::Mat* id) {
  const Camera& cam = plan.camera;
  if (bgr) bgr->create(cam.height, cam.width, CV_8UC3);
  if (id) {
    id->create(cam.height, cam.width, CV_8UC1);
    id->setTo(cv::Scalar(0));
  }
  Painter painter(plan, frame, bgr, id);
  if (bgr) {
    painter.DrawSky();
    painter.DrawGround();
    painter.DrawRoad();
    // Aerial perspective on the ground: blend far rows toward the haze colour.
    const FrameState& fs = painter.fs();
    const int horizon = static_cast<int>(std::ceil(HorizonRow(cam, fs)));
    for (int y = std::max(0, horizon); y < cam.height; ++y) {
      const double w = HazeWeight(GroundDistanceOfRow(cam, fs, y + 0.5));
      if (w < 0.004) break;
      cv::Mat row = bgr->row(y);
      cv::addWeighted(row, 1 - w, cv::Mat(row.size(), row.type(), kHaze), w, 0, row);
    }
    painter.DrawRoadside();
  }
  for (size_t i : DrawOrder(plan, frame)) painter.DrawVehicle(i);
  painter.DrawHood();
  if (!bgr) return;
  const FrameState& fs = plan.frames[static_cast<size_t>(frame)];
  if (fs.gain != 1) bgr->convertTo(*bgr, -1, fs.gain, 0);
  cv::multiply(*bgr, plan.vignette, *bgr, 1.0 / 255.0);
  cv::GaussianBlur(*bgr, *bgr, cv::Size(3, 3), 0.6);
  cv::Mat noise(cam.height, cam.width, CV_16SC3);
  cv::RNG rng(plan.options.seed * 1000003ull + static_cast<uint64_t>(frame) * 7919ull + 17);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.5);
  cv::add(*bgr, noise, *bgr, cv::noArray(), CV_8UC3);
}

}  // namespace trajcast::synth
