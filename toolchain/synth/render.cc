// The renderer: sky, hills, ground, road and markings, roadside trees and posts, vehicles far to
// near with their details and shadows, the ego's hood; then the cloud-shadow gain, vignette, a
// slight blur and Gaussian sensor noise. Polygons are clipped at the camera's near plane and
// filled with OpenCV (anti-aliased, 4 bits of subpixel precision).
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "toolchain/synth/painter.h"
#include "toolchain/synth/synth_internal.h"

namespace trajcast::synth {
namespace painter {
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

}  // namespace painter

using namespace painter;  // painter.h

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
