// Road and camera geometry, vehicle kinematics and vehicle part projection.
#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "toolchain/synth/synth_internal.h"

namespace trajcast::synth {
namespace {

// Cosine ease from 0 to 1 over x in [0, 1], and its derivative.
double Smooth(double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  return 0.5 * (1 - std::cos(kPi * x));
}
double SmoothRate(double x) {
  if (x <= 0 || x >= 1) return 0;
  return 0.5 * kPi * std::sin(kPi * x);
}
// Integral of Smooth from 0 to x.
double SmoothIntegral(double x) {
  if (x <= 0) return 0;
  if (x >= 1) return x - 0.5;
  return 0.5 * x - std::sin(kPi * x) / (2 * kPi);
}

double Lookup(const std::vector<double>& table, double z) {
  const double u = (z - kZMin) / kZStep;
  const double last = static_cast<double>(table.size() - 1);
  if (u <= 0) return table[0] + (table[1] - table[0]) * u;
  if (u >= last) {
    const size_t n = table.size();
    return table[n - 1] + (table[n - 1] - table[n - 2]) * (u - last);
  }
  const size_t i = static_cast<size_t>(u);
  const double f = u - static_cast<double>(i);
  return table[i] + (table[i + 1] - table[i]) * f;
}

cv::Point3d LocalToCamera(const FrameState& fs, double x, double zl, double height) {
  const double xr = x - fs.d_ego;
  const double cy = std::cos(fs.yaw), sy = std::sin(fs.yaw);
  const double xc = xr * cy - zl * sy;
  const double z0 = xr * sy + zl * cy;
  const double ydown = kCameraHeight - height;
  const double cp = std::cos(fs.pitch), sp = std::sin(fs.pitch);
  return {xc, ydown * cp - z0 * sp, ydown * sp + z0 * cp};
}

}  // namespace

const char* ClassName(VehicleClass cls) {
  switch (cls) {
    case VehicleClass::kCar: return "car";
    case VehicleClass::kVan: return "van";
    case VehicleClass::kTruck: return "truck";
  }
  return "car";
}

const char* LaneName(int lane) {
  static const char* const kNames[5] = {"left", "centre", "right", "opposite_inner", "opposite_outer"};
  return kNames[std::clamp(lane, 0, 4)];
}

// ---- ego ----
double EgoPlan::Speed(double t) const { return v0 + amp * std::sin(2 * kPi * t / period + phase); }
double EgoPlan::S(double t) const {
  const double w = 2 * kPi / period;
  return v0 * t - amp / w * (std::cos(w * t + phase) - std::cos(phase));
}
double EgoPlan::D(double t) const {
  return wander_amp * std::sin(2 * kPi * t / wander_period + wander_phase) +
         weave_amp * std::sin(2 * kPi * t / weave_period + weave_phase);
}
double EgoPlan::DRate(double t) const {
  return wander_amp * 2 * kPi / wander_period * std::cos(2 * kPi * t / wander_period + wander_phase) +
         weave_amp * 2 * kPi / weave_period * std::cos(2 * kPi * t / weave_period + weave_phase);
}

// ---- other vehicles ----
double VehiclePlan::Speed(double t) const {
  double speed = v + amp * std::sin(2 * kPi * t / period + phase);
  for (const SpeedChange& c : speed_changes) speed += c.dv * Smooth((t - c.t0) / c.duration);
  return speed;
}
double VehiclePlan::Accel(double t) const {
  double a = amp * 2 * kPi / period * std::cos(2 * kPi * t / period + phase);
  for (const SpeedChange& c : speed_changes) a += c.dv * SmoothRate((t - c.t0) / c.duration) / c.duration;
  return a;
}
double VehiclePlan::S(double t, double s_ego0) const {
  const double w = 2 * kPi / period;
  double s = s_ego0 + z0 + v * t - amp / w * (std::cos(w * t + phase) - std::cos(phase));
  for (const SpeedChange& c : speed_changes) s += c.dv * c.duration * SmoothIntegral((t - c.t0) / c.duration);
  return s;
}
double VehiclePlan::D(double t) const {
  double d = LaneD(lane0);
  for (const LaneChangePlan& lc : lane_changes) d += (LaneD(lc.to) - LaneD(lc.from)) * Smooth((t - lc.t0) / lc.duration);
  return d;
}
double VehiclePlan::DRate(double t) const {
  double r = 0;
  for (const LaneChangePlan& lc : lane_changes) {
    r += (LaneD(lc.to) - LaneD(lc.from)) * SmoothRate((t - lc.t0) / lc.duration) / lc.duration;
  }
  return r;
}

// ---- frame state ----
FrameState MakeFrameState(const ScenePlan& plan, double t) {
  FrameState fs;
  const EgoPlan& e = plan.ego;
  fs.t = t;
  fs.s_ego = plan.s_ego0 + e.S(t);
  fs.d_ego = e.D(t);
  fs.v_ego = e.Speed(t);
  fs.yaw = std::atan2(e.DRate(t), fs.v_ego) + e.jitter_amp * std::sin(2 * kPi * t / e.jitter_period + e.jitter_phase);
  fs.pitch = e.pitch0 + e.pitch_amp * std::sin(2 * kPi * t / e.pitch_period + e.pitch_phase) +
             e.bump_amp * std::sin(2 * kPi * t / e.bump_period + e.bump_phase);
  auto theta = [&](double s) {  // road heading: integral of the curvature
    double h = 0;
    for (size_t k = 0; k < plan.curv_a.size(); ++k) h -= plan.curv_a[k] / plan.curv_w[k] * std::cos(plan.curv_w[k] * s + plan.curv_p[k]);
    return h;
  };
  const double theta0 = theta(fs.s_ego);
  fs.heading = theta0 + fs.yaw;
  const size_t n = static_cast<size_t>(std::lround((kZMax - kZMin) / kZStep)) + 1;
  const size_t i0 = static_cast<size_t>(std::lround(-kZMin / kZStep));
  fs.cx.assign(n, 0.0);
  fs.cz.assign(n, 0.0);
  fs.ch.assign(n, 0.0);
  for (size_t i = 0; i < n; ++i) fs.ch[i] = theta(fs.s_ego + kZMin + kZStep * static_cast<double>(i)) - theta0;
  // Trapezoid integration of the unit tangent outward from the ego (index i0, z = 0).
  for (size_t i = i0 + 1; i < n; ++i) {
    fs.cx[i] = fs.cx[i - 1] + 0.5 * kZStep * (std::sin(fs.ch[i]) + std::sin(fs.ch[i - 1]));
    fs.cz[i] = fs.cz[i - 1] + 0.5 * kZStep * (std::cos(fs.ch[i]) + std::cos(fs.ch[i - 1]));
  }
  for (size_t i = i0; i-- > 0;) {
    fs.cx[i] = fs.cx[i + 1] - 0.5 * kZStep * (std::sin(fs.ch[i]) + std::sin(fs.ch[i + 1]));
    fs.cz[i] = fs.cz[i + 1] - 0.5 * kZStep * (std::cos(fs.ch[i]) + std::cos(fs.ch[i + 1]));
  }
  const double f = t * plan.options.fps;
  if (f <= plan.dim0) {
    fs.gain = 1;
  } else if (f < plan.dim1) {
    fs.gain = 1 - (1 - plan.min_gain) * Smooth((f - plan.dim0) / std::max(1, plan.dim1 - plan.dim0));
  } else if (f <= plan.rise0) {
    fs.gain = plan.min_gain;
  } else if (f < plan.rise1) {
    fs.gain = plan.min_gain + (1 - plan.min_gain) * Smooth((f - plan.rise0) / std::max(1, plan.rise1 - plan.rise0));
  } else {
    fs.gain = 1;
  }
  return fs;
}

cv::Point3d RoadToCamera(const FrameState& fs, double z, double d, double height) {
  const double h = Lookup(fs.ch, z);
  const double x = Lookup(fs.cx, z) + d * std::cos(h);
  const double zl = Lookup(fs.cz, z) - d * std::sin(h);
  return LocalToCamera(fs, x, zl, height);
}

cv::Point3d VehicleToCamera(const FrameState& fs, const Pose& pose, double a, double b, double y) {
  const double h = Lookup(fs.ch, pose.z);
  const double bx = Lookup(fs.cx, pose.z) + pose.d * std::cos(h);
  const double bz = Lookup(fs.cz, pose.z) - pose.d * std::sin(h);
  const double H = h + pose.heading;
  const double x = bx + a * std::cos(H) + b * std::sin(H);
  const double zl = bz - a * std::sin(H) + b * std::cos(H);
  return LocalToCamera(fs, x, zl, y);
}

std::vector<cv::Point2d> ClipProject(const Camera& cam, const std::vector<cv::Point3d>& poly) {
  std::vector<cv::Point2d> out;
  const size_t n = poly.size();
  if (n < 3) return out;
  bool all_in = true;
  for (const auto& p : poly) all_in = all_in && p.z >= kNearPlane;
  if (all_in) {
    out.reserve(n);
    for (const auto& p : poly) out.push_back(Project(cam, p));
    return out;
  }
  // Sutherland-Hodgman against the plane z = kNearPlane.
  std::vector<cv::Point3d> clipped;
  for (size_t i = 0; i < n; ++i) {
    const cv::Point3d& a = poly[i];
    const cv::Point3d& b = poly[(i + 1) % n];
    const bool ain = a.z >= kNearPlane, bin = b.z >= kNearPlane;
    if (ain) clipped.push_back(a);
    if (ain != bin) {
      const double t = (kNearPlane - a.z) / (b.z - a.z);
      clipped.push_back(a + (b - a) * t);
    }
  }
  if (clipped.size() < 3) return out;
  for (const auto& p : clipped) out.push_back(Project(cam, p));
  return out;
}

double GroundDistanceOfRow(const Camera& cam, const FrameState& fs, double row) {
  const double yn = (row - cam.cy) / cam.f;
  const double cp = std::cos(fs.pitch), sp = std::sin(fs.pitch);
  const double denom = yn * cp + sp;
  if (denom <= 1e-6) return 1e6;
  const double t = kCameraHeight / denom;
  return std::min(1e6, (-yn * sp + cp) * t);
}

Pose VehiclePose(const FrameState& fs, const VehiclePlan& plan, double s_ego0) {
  Pose p;
  p.z = plan.S(fs.t, s_ego0) - fs.s_ego;
  p.d = plan.D(fs.t);
  p.heading = std::atan2(plan.DRate(fs.t), plan.Speed(fs.t));
  return p;
}

// ---- vehicle parts ----
std::vector<Part> VehicleParts(const VehiclePlan& plan) {
  const double L = plan.info.length_m, W = plan.info.width_m, H = plan.info.height_m;
  const cv::Scalar tyre(22, 22, 24);
  std::vector<Part> parts;
  auto tyres = [&](double b, double radius, double tyre_width, double inset) {
    parts.push_back({PartKind::kTyre, -W / 2 + inset, -W / 2 + inset + tyre_width, b - 0.6 * radius, b + 0.6 * radius, 0,
                     2 * radius, tyre});
    parts.push_back({PartKind::kTyre, W / 2 - inset - tyre_width, W / 2 - inset, b - 0.6 * radius, b + 0.6 * radius, 0,
                     2 * radius, tyre});
  };
  switch (plan.info.cls) {
    case VehicleClass::kCar: {
      const double clearance = 0.26, belt = 0.58 * H;
      tyres(-L / 2 + 0.85, 0.31, 0.2, 0.04);
      tyres(L / 2 - 0.9, 0.31, 0.2, 0.04);
      parts.push_back({PartKind::kBody, -W / 2, W / 2, -L / 2, L / 2, clearance, belt, plan.colour});
      const double trunk = 0.35 + 0.45 * plan.phase / (2 * kPi);  // hatchback .. saloon
      parts.push_back({PartKind::kCabin, -0.43 * W, 0.43 * W, -L / 2 + trunk, L / 2 - 1.25, belt, H, plan.colour});
      break;
    }
    case VehicleClass::kVan: {
      tyres(-L / 2 + 0.9, 0.34, 0.22, 0.05);
      tyres(L / 2 - 0.95, 0.34, 0.22, 0.05);
      parts.push_back({PartKind::kBox, -W / 2, W / 2, -L / 2, L / 2 - 0.85, 0.34, H, plan.colour});
      parts.push_back({PartKind::kBody, -0.97 * W / 2, 0.97 * W / 2, L / 2 - 0.85, L / 2, 0.34, 1.05, plan.colour});
      break;
    }
    case VehicleClass::kTruck: {
      tyres(-L / 2 + 1.3, 0.5, 0.55, 0.05);
      tyres(-L / 2 + 2.45, 0.5, 0.55, 0.05);
      tyres(L / 2 - 1.3, 0.5, 0.3, 0.08);
      parts.push_back({PartKind::kTrailer, -W / 2, W / 2, -L / 2, L / 2 - 2.7, 1.1, H, plan.colour});
      parts.push_back({PartKind::kCab, -0.97 * W / 2, 0.97 * W / 2, L / 2 - 2.45, L / 2, 0.6, std::min(H - 0.5, 3.15),
                       plan.second_colour});
      parts.push_back({PartKind::kBox, -W / 2 + 0.15, W / 2 - 0.15, -L / 2 + 0.05, -L / 2 + 0.2, 0.42, 0.6,
                       cv::Scalar(40, 40, 44)});  // underride bar
      break;
    }
  }
  return parts;
}

std::vector<ProjectedPart> ProjectVehicle(const Camera& cam, const FrameState& fs, const Pose& pose,
                                          const std::vector<Part>& parts) {
  std::vector<ProjectedPart> out;
  std::vector<double> keys;
  for (const Part& part : parts) {
    ProjectedPart pp;
    pp.part = &part;
    const double am = 0.5 * (part.a0 + part.a1), bm = 0.5 * (part.b0 + part.b1), ym = 0.5 * (part.y0 + part.y1);
    const cv::Point3d centre = VehicleToCamera(fs, pose, am, bm, ym);
    pp.depth = centre.z;
    auto P = [&](double a, double b, double y) { return VehicleToCamera(fs, pose, a, b, y); };
    struct FaceDef {
      std::array<cv::Point3d, 4> c;
      cv::Point3d normal_end;  // centre of the face moved 1 m along its outward normal
      double shade;
    };
    const double a0 = part.a0, a1 = part.a1, b0 = part.b0, b1 = part.b1, y0 = part.y0, y1 = part.y1;
    const FaceDef defs[5] = {
        {{P(a0, b0, y0), P(a1, b0, y0), P(a1, b0, y1), P(a0, b0, y1)}, P(am, b0 - 1, ym), 0.80},
        {{P(a1, b1, y0), P(a0, b1, y0), P(a0, b1, y1), P(a1, b1, y1)}, P(am, b1 + 1, ym), 0.86},
        {{P(a0, b1, y0), P(a0, b0, y0), P(a0, b0, y1), P(a0, b1, y1)}, P(a0 - 1, bm, ym), 0.60},
        {{P(a1, b0, y0), P(a1, b1, y0), P(a1, b1, y1), P(a1, b0, y1)}, P(a1 + 1, bm, ym), 0.70},
        {{P(a0, b0, y1), P(a1, b0, y1), P(a1, b1, y1), P(a0, b1, y1)}, P(am, bm, y1 + 1), 1.04},
    };
    std::vector<cv::Point2f> all;
    for (int f = 0; f < 5; ++f) {
      const FaceDef& d = defs[f];
      const cv::Point3d fc = (d.c[0] + d.c[1] + d.c[2] + d.c[3]) * 0.25;
      const cv::Point3d fcc = f == 0   ? P(am, b0, ym)
                              : f == 1 ? P(am, b1, ym)
                              : f == 2 ? P(a0, bm, ym)
                              : f == 3 ? P(a1, bm, ym)
                                       : P(am, bm, y1);
      const cv::Point3d normal = d.normal_end - fcc;
      if (normal.dot(fc) >= 0) continue;  // back face
      ProjectedFace face;
      face.face = f;
      face.corners = d.c;
      face.shade = d.shade;
      face.polygon = ClipProject(cam, {d.c[0], d.c[1], d.c[2], d.c[3]});
      if (face.polygon.empty()) continue;
      for (const auto& p : face.polygon) all.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
      pp.faces.push_back(std::move(face));
    }
    if (pp.faces.empty()) continue;
    std::vector<cv::Point2f> hull;
    cv::convexHull(all, hull);
    for (const auto& p : hull) pp.hull.emplace_back(p.x, p.y);
    // Painting order: tyres first; a car's cabin right after its body (it sits on top of it);
    // other parts far to near.
    double key = pp.depth;
    if (part.kind == PartKind::kTyre) key = 1e9;
    out.push_back(std::move(pp));
    keys.push_back(key);
  }
  // Stable order by key (descending); then a cabin that came before its body moves right after it.
  std::vector<size_t> idx(out.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return keys[a] > keys[b]; });
  auto find_kind = [&](PartKind kind) {
    for (size_t i = 0; i < idx.size(); ++i) {
      if (out[idx[i]].part->kind == kind) return i;
    }
    return idx.size();
  };
  const size_t cabin = find_kind(PartKind::kCabin), body = find_kind(PartKind::kBody);
  if (cabin < body && body < idx.size()) {
    const size_t c = idx[cabin];
    idx.erase(idx.begin() + static_cast<std::ptrdiff_t>(cabin));
    idx.insert(idx.begin() + static_cast<std::ptrdiff_t>(body), c);  // body moved up by one
  }
  std::vector<ProjectedPart> sorted;
  sorted.reserve(out.size());
  for (size_t i : idx) sorted.push_back(std::move(out[i]));
  return sorted;
}

}  // namespace trajcast::synth
