// The vehicles: bodies, cabins, trailers and tyres with their details (glass, lights, plates,
// brake lights), shadows and haze, far to near.
#include <algorithm>
#include <cmath>

#include "toolchain/synth/painter.h"

namespace trajcast::synth::painter {

namespace {

// The strokes of one face of one vehicle part, in the vehicle's frame: rectangles on the rear
// (b = b0) or front (b = b1) face in (a, y), rectangles and discs on a side face (a = a0 or a1) in
// (b, y), number plates; every colour hazed by the part's distance. One function per part kind.
class FaceDetails {
 public:
  FaceDetails(const Painter& painter, const VehiclePlan& v, const Pose& pose, const ProjectedPart& pp,
              const ProjectedFace& face, double haze, bool braking)
      : painter_(painter), v_(v), pose_(pose), p_(*pp.part), face_(face.face), haze_(haze), braking_(braking),
        W(v.info.width_m), L(v.info.length_m), body(p_.colour), tail(braking ? kRedBright : kRed),
        side_a_(face.face == 2 ? p_.a0 - kEps : p_.a1 + kEps), is_side_(face.face == 2 || face.face == 3) {}

  void Tyre() const {
    if (is_side_) Disc(0.5 * (p_.b0 + p_.b1), 0.5 * p_.y1, 0.25 * p_.y1, cv::Scalar(120, 120, 124));
  }
  void CarBody() const;
  void VanBonnet() const;
  void Cabin() const;
  void VanBox() const;
  void Trailer() const;
  void Cab() const;

 private:
  static constexpr double kEps = 0.005;
  cv::Scalar H(const cv::Scalar& c) const { return Mix(c, kHaze, haze_); }
  void Rear(double a0, double a1, double y0, double y1, const cv::Scalar& c) const {
    painter_.Paint(painter_.InVehicle(pose_, {{a0, p_.b0 - kEps, y0}, {a1, p_.b0 - kEps, y0}, {a1, p_.b0 - kEps, y1},
                                              {a0, p_.b0 - kEps, y1}}),
                   H(c));
  }
  void Front(double a0, double a1, double y0, double y1, const cv::Scalar& c) const {
    painter_.Paint(painter_.InVehicle(pose_, {{a0, p_.b1 + kEps, y0}, {a1, p_.b1 + kEps, y0}, {a1, p_.b1 + kEps, y1},
                                              {a0, p_.b1 + kEps, y1}}),
                   H(c));
  }
  void Side(double b0, double b1, double y0, double y1, const cv::Scalar& c) const {
    painter_.Paint(painter_.InVehicle(pose_, {{side_a_, b0, y0}, {side_a_, b1, y0}, {side_a_, b1, y1}, {side_a_, b0, y1}}),
                   H(c));
  }
  void Disc(double b, double y, double r, const cv::Scalar& c) const {
    std::vector<cv::Point3d> pts;
    for (int i = 0; i < 16; ++i) {
      const double a = 2 * kPi * i / 16;
      pts.emplace_back(side_a_, b + r * std::cos(a), y + r * std::sin(a));
    }
    painter_.Paint(painter_.InVehicle(pose_, pts), H(c));
  }
  // A wheel on the side: tyre ring, tyre and hub.
  void Wheel(double b, double y, double r_ring, double r_tyre, double r_hub) const {
    Disc(b, y, r_ring, kDark * 0.5);
    Disc(b, y, r_tyre, kTyre);
    Disc(b, y, r_hub, cv::Scalar(150, 150, 154));
  }
  void Plate(bool at_rear, double y0) const {
    auto f = [&](double a0, double a1, double ya, double yb, const cv::Scalar& c) {
      if (at_rear) {
        Rear(a0, a1, ya, yb, c);
      } else {
        Front(a0, a1, ya, yb, c);
      }
    };
    f(-0.26, 0.26, y0, y0 + 0.12, kPlate);
    for (int i = 0; i < 6; ++i) {
      const double a = -0.22 + 0.075 * i;
      f(a, a + 0.045, y0 + 0.025, y0 + 0.095, kDark);
    }
  }

  const Painter& painter_;
  const VehiclePlan& v_;
  const Pose& pose_;
  const Part& p_;
  const int face_;
  const double haze_;
  const bool braking_;
  const double W, L;  // the vehicle's width and length
  const cv::Scalar body, tail;
  const double side_a_;
  const bool is_side_;
};

void FaceDetails::CarBody() const {
  const double c0 = p_.y0, hh = p_.y1 - p_.y0;
  if (face_ == 0) {
    Rear(-W / 2, W / 2, c0, c0 + 0.3 * hh, body * 0.72);
    Rear(-W / 2, W / 2, c0, c0 + 0.07, kDark);
    Rear(-W / 2 + 0.03, -W / 2 + 0.38, c0 + 0.5 * hh, c0 + 0.88 * hh, tail);
    Rear(W / 2 - 0.38, W / 2 - 0.03, c0 + 0.5 * hh, c0 + 0.88 * hh, tail);
    Rear(-W / 2 + 0.08, -W / 2 + 0.2, c0 + 0.6 * hh, c0 + 0.8 * hh, braking_ ? cv::Scalar(150, 150, 255) : kRed * 1.3);
    Rear(W / 2 - 0.2, W / 2 - 0.08, c0 + 0.6 * hh, c0 + 0.8 * hh, braking_ ? cv::Scalar(150, 150, 255) : kRed * 1.3);
    Rear(-W / 2 + 0.38, W / 2 - 0.38, c0 + 0.9 * hh, c0 + 0.93 * hh, body * 0.6);
    Plate(true, c0 + 0.3 * hh);
  } else if (face_ == 1) {
    Front(-W / 2, W / 2, c0, c0 + 0.25 * hh, kDark);
    Front(-0.38, 0.38, c0 + 0.28 * hh, c0 + 0.6 * hh, kDark * 0.8);
    Front(-W / 2 + 0.05, -W / 2 + 0.42, c0 + 0.6 * hh, c0 + 0.85 * hh, kHeadlight);
    Front(W / 2 - 0.42, W / 2 - 0.05, c0 + 0.6 * hh, c0 + 0.85 * hh, kHeadlight);
    Plate(false, c0 + 0.08 * hh);
  } else if (is_side_) {
    Side(-L / 2, L / 2, p_.y0, p_.y0 + 0.12, kDark);
    Side(-0.1, -0.08, p_.y0 + 0.1, p_.y1 - 0.03, body * 0.55);
    Side(0.95, 0.97, p_.y0 + 0.1, p_.y1 - 0.03, body * 0.55);
    for (double b : {-L / 2 + 0.85, L / 2 - 0.9}) Wheel(b, 0.31, 0.36, 0.3, 0.17);
    Side(-L / 2, -L / 2 + 0.12, p_.y0 + 0.5 * (p_.y1 - p_.y0), p_.y1 - 0.05, tail);
    Side(L / 2 - 0.12, L / 2, p_.y0 + 0.55 * (p_.y1 - p_.y0), p_.y1 - 0.06, kHeadlight);
  }
}

void FaceDetails::VanBonnet() const {
  if (face_ == 1) {
    Front(-0.5, 0.5, p_.y0 + 0.2, p_.y1 - 0.12, kDark * 0.8);
    Front(-W / 2 + 0.05, -W / 2 + 0.4, p_.y1 - 0.3, p_.y1 - 0.1, kHeadlight);
    Front(W / 2 - 0.4, W / 2 - 0.05, p_.y1 - 0.3, p_.y1 - 0.1, kHeadlight);
    Front(-W / 2, W / 2, p_.y0, p_.y0 + 0.18, kDark);
    Plate(false, p_.y0 + 0.22);
  } else if (is_side_) {
    Wheel(L / 2 - 0.95, 0.34, 0.4, 0.33, 0.18);
  }
}

void FaceDetails::Cabin() const {
  if (face_ == 0) {
    Rear(p_.a0 + 0.06, p_.a1 - 0.06, p_.y0 + 0.05, p_.y1 - 0.07, kGlass);
    Rear(p_.a0 + 0.1, p_.a1 - 0.3, p_.y0 + 0.3 * (p_.y1 - p_.y0), p_.y1 - 0.1, kGlassLight);
    if (braking_) Rear(-0.15, 0.15, p_.y1 - 0.06, p_.y1 - 0.02, kRedBright);
  } else if (face_ == 1) {
    Front(p_.a0 + 0.05, p_.a1 - 0.05, p_.y0 + 0.04, p_.y1 - 0.05, kGlass);
    Front(p_.a0 + 0.3, p_.a1 - 0.1, p_.y0 + 0.35 * (p_.y1 - p_.y0), p_.y1 - 0.08, kGlassLight);
  } else if (is_side_) {
    Side(p_.b0 + 0.12, p_.b1 - 0.1, p_.y0 + 0.05, p_.y1 - 0.08, kGlass);
    Side(0.5 * (p_.b0 + p_.b1) - 0.05, 0.5 * (p_.b0 + p_.b1) + 0.05, p_.y0, p_.y1, body * 0.5);
  }
}

void FaceDetails::VanBox() const {
  if (v_.info.cls != VehicleClass::kVan) return;  // the truck's underride bar has no details
  const double top = p_.y1;
  if (face_ == 0) {
    Rear(-W / 2 + 0.12, -0.05, top - 0.85, top - 0.22, kGlass);
    Rear(0.05, W / 2 - 0.12, top - 0.85, top - 0.22, kGlass);
    Rear(-0.012, 0.012, p_.y0 + 0.2, top - 0.05, body * 0.45);
    Rear(-W / 2 + 0.02, -W / 2 + 0.14, p_.y0 + 0.35, p_.y0 + 0.95, tail);
    Rear(W / 2 - 0.14, W / 2 - 0.02, p_.y0 + 0.35, p_.y0 + 0.95, tail);
    Rear(-W / 2, W / 2, p_.y0, p_.y0 + 0.2, kDark);
    Plate(true, p_.y0 + 0.24);
    if (braking_) Rear(-0.18, 0.18, top - 0.12, top - 0.05, kRedBright);
  } else if (face_ == 1) {
    Front(-W / 2 + 0.08, W / 2 - 0.08, 1.15, top - 0.12, kGlass);
    Front(-W / 2 + 0.4, W / 2 - 0.1, 1.5, top - 0.15, kGlassLight);
  } else if (is_side_) {
    Side(p_.b1 - 1.1, p_.b1 - 0.1, 1.2, top - 0.25, kGlass);
    Side(-L / 2, p_.b1, p_.y0, p_.y0 + 0.12, kDark);
    Wheel(-L / 2 + 0.9, 0.34, 0.4, 0.33, 0.18);
  }
}

void FaceDetails::Trailer() const {
  if (face_ == 0) {
    const double y0 = p_.y0, y1 = p_.y1;
    Rear(-W / 2, W / 2, y0, y0 + 0.12, body * 0.5);
    Rear(-W / 2, -W / 2 + 0.06, y0, y1, body * 0.62);
    Rear(W / 2 - 0.06, W / 2, y0, y1, body * 0.62);
    Rear(-W / 2, W / 2, y1 - 0.08, y1, body * 0.62);
    Rear(-0.015, 0.015, y0 + 0.1, y1 - 0.08, body * 0.45);
    for (double a : {-0.55, 0.55}) Rear(a - 0.02, a + 0.02, y0 + 0.15, y1 - 0.15, body * 0.55);  // locking bars
    for (double y : {y0 + 0.5, y1 - 0.6}) {
      Rear(-W / 2 + 0.06, -W / 2 + 0.18, y, y + 0.12, kDark);
      Rear(W / 2 - 0.18, W / 2 - 0.06, y, y + 0.12, kDark);
    }
    Rear(-W / 2 + 0.1, -W / 2 + 0.45, y0 + 0.14, y0 + 0.3, tail);
    Rear(W / 2 - 0.45, W / 2 - 0.1, y0 + 0.14, y0 + 0.3, tail);
    Rear(-0.9, 0.9, y1 - 0.75, y1 - 0.55, v_.second_colour);  // company stripe
    Plate(true, y0 + 0.14);
  } else if (is_side_) {
    Side(p_.b0 + 0.3, p_.b1 - 0.3, p_.y1 - 0.75, p_.y1 - 0.55, v_.second_colour);
    Side(p_.b0, p_.b1, p_.y0, p_.y0 + 0.15, body * 0.5);
    for (double b : {-L / 2 + 1.3, -L / 2 + 2.45}) {
      Disc(b, 0.5, 0.5, kTyre);
      Disc(b, 0.5, 0.26, cv::Scalar(140, 140, 144));
    }
  }
}

void FaceDetails::Cab() const {
  if (face_ == 1) {
    Front(-W / 2 + 0.1, W / 2 - 0.1, p_.y1 - 1.05, p_.y1 - 0.15, kGlass);
    Front(-W / 2 + 0.5, W / 2 - 0.15, p_.y1 - 0.85, p_.y1 - 0.2, kGlassLight);
    Front(-0.7, 0.7, p_.y0 + 0.45, p_.y1 - 1.25, kDark);
    for (double y = p_.y0 + 0.55; y < p_.y1 - 1.3; y += 0.14) Front(-0.68, 0.68, y, y + 0.04, kDark * 1.8);
    Front(-W / 2 + 0.08, -W / 2 + 0.45, p_.y0 + 0.3, p_.y0 + 0.5, kHeadlight);
    Front(W / 2 - 0.45, W / 2 - 0.08, p_.y0 + 0.3, p_.y0 + 0.5, kHeadlight);
    Front(-W / 2, W / 2, p_.y0, p_.y0 + 0.25, kDark);
  } else if (is_side_) {
    Side(p_.b1 - 1.0, p_.b1 - 0.15, p_.y1 - 1.0, p_.y1 - 0.2, kGlass);
    Disc(L / 2 - 1.3, 0.5, 0.5, kTyre);
    Disc(L / 2 - 1.3, 0.5, 0.26, cv::Scalar(140, 140, 144));
  } else if (face_ == 0) {
    Rear(-W / 2, W / 2, p_.y0, p_.y1, body * 0.5);
  }
}

}  // namespace

void Painter::VehicleDetails(const VehiclePlan& v, const Pose& pose, const ProjectedPart& pp, const ProjectedFace& face,
                             double haze, bool braking) const {
  const FaceDetails d(*this, v, pose, pp, face, haze, braking);
  switch (pp.part->kind) {
    case PartKind::kTyre:
      d.Tyre();
      break;
    case PartKind::kBody:
      if (v.info.cls == VehicleClass::kCar) {
        d.CarBody();
      } else {
        d.VanBonnet();
      }
      break;
    case PartKind::kCabin:
      d.Cabin();
      break;
    case PartKind::kBox:
      d.VanBox();
      break;
    case PartKind::kTrailer:
      d.Trailer();
      break;
    case PartKind::kCab:
      d.Cab();
      break;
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
