// The vehicles: bodies, cabins, trailers and tyres with their details (glass, lights, plates,
// brake lights), shadows and haze, far to near.
#include <algorithm>
#include <cmath>

#include "toolchain/synth/painter.h"

namespace trajcast::synth::painter {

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

}  // namespace trajcast::synth::painter
