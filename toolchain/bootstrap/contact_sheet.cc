#include "toolchain/bootstrap/contact_sheet.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "formats/atomic_file.h"

namespace trajcast::bootstrap {
namespace {

const cv::Scalar kGreen(60, 200, 60), kRed(40, 40, 230), kYellow(0, 220, 255), kGrey(170, 170, 170),
    kWhite(255, 255, 255), kBlack(0, 0, 0);

cv::Scalar TrackColour(int64_t id) {
  static const cv::Scalar colours[] = {{255, 120, 0}, {0, 200, 255}, {200, 0, 255}, {0, 255, 120},
                                       {255, 0, 120}, {120, 255, 0}};
  return colours[static_cast<size_t>(id) % 6];
}

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale, cv::Scalar colour, int thick = 1) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, kBlack, thick + 2, cv::LINE_AA);
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thick, cv::LINE_AA);
}

cv::Rect Px(const cv::Rect2f& r) {
  return cv::Rect(cvRound(r.x), cvRound(r.y), cvRound(r.width), cvRound(r.height));
}

// The box with one box-size of context on each side, clipped, fitted into a tile; the box drawn.
cv::Mat CropTile(const cv::Mat& frame, const cv::Rect2f& box, cv::Size tile, const std::string& label,
                 cv::Scalar colour) {
  cv::Mat out(tile, CV_8UC3, cv::Scalar(40, 40, 40));
  if (!frame.empty()) {
    const cv::Rect all(0, 0, frame.cols, frame.rows);
    const cv::Rect b = Px(box);
    cv::Rect ctx = cv::Rect(b.x - b.width, b.y - b.height, 3 * b.width, 3 * b.height) & all;
    if (ctx.area() > 0) {
      const double scale = std::min(static_cast<double>(tile.width) / ctx.width,
                                    static_cast<double>(tile.height) / ctx.height);
      cv::Mat crop;
      cv::resize(frame(ctx), crop, cv::Size(std::max(1, cvRound(ctx.width * scale)), std::max(1, cvRound(ctx.height * scale))),
                 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
      const cv::Point off((tile.width - crop.cols) / 2, (tile.height - crop.rows) / 2);
      crop.copyTo(out(cv::Rect(off, crop.size())));
      const cv::Rect inner(off.x + cvRound((b.x - ctx.x) * scale), off.y + cvRound((b.y - ctx.y) * scale),
                           cvRound(b.width * scale), cvRound(b.height * scale));
      cv::rectangle(out, inner, colour, 2);
    }
  }
  Text(out, label, cv::Point(6, 20), 0.55, kWhite);
  return out;
}

const cv::Rect2f& BoxAt(const BootTrack& t, int offset) {
  return t.boxes[static_cast<size_t>(std::clamp(offset, 0, static_cast<int>(t.boxes.size()) - 1))];
}

}  // namespace

std::vector<int> StripOffsets(int beta) {
  std::vector<int> out;
  for (int i = 0; i < 6; ++i) out.push_back(static_cast<int>(std::lround(static_cast<double>(beta) * i / 5)));
  return out;
}

cv::Mat RenderTrackSheet(const std::string& sequence, const BootTrack& t, const WindowFrames& w) {
  const int width = 960, header = 64, tile_h = 260;
  const double scale = static_cast<double>(width) / w.first.cols;
  const int path_h = cvRound(w.first.rows * scale);
  cv::Mat sheet(header + tile_h + path_h, width, CV_8UC3, cv::Scalar(25, 25, 25));

  char buf[256];
  const int64_t last_frame = t.start_frame + static_cast<int64_t>(t.boxes.size()) - 1;
  std::snprintf(buf, sizeof buf, "%s  window %d  track %lld  %s %.2f  frames %lld-%lld", sequence.c_str(), t.window,
                static_cast<long long>(t.track_id), t.cls.c_str(), t.score, static_cast<long long>(t.start_frame),
                static_cast<long long>(last_frame));
  Text(sheet, buf, cv::Point(8, 24), 0.6, kWhite);
  std::string fired;
  for (int c = 0; c < kNumChecks; ++c) {
    if (t.checks[static_cast<size_t>(c)].judged && t.checks[static_cast<size_t>(c)].failed) {
      fired += (fired.empty() ? " by " : ",") + std::string(CheckName(c));
    }
  }
  std::snprintf(buf, sizeof buf, "auto: %s%s   KL(end||pos) = %.3f   KL(end||neg) = %.3f%s",
                t.flagged ? "FAILED" : "ok", fired.c_str(), t.verdict.kl_positive, t.verdict.kl_negative,
                t.lost ? "   (MIL lost the target)" : "");
  Text(sheet, buf, cv::Point(8, 52), 0.65, t.flagged ? kRed : kGreen, 2);

  const cv::Size tile(width / 3, tile_h);
  const int mid = std::min(w.middle_offset, static_cast<int>(t.boxes.size()) - 1);
  const int last = static_cast<int>(t.boxes.size()) - 1;
  const cv::Mat tiles[3] = {
      CropTile(w.first, BoxAt(t, 0), tile, "first (detection) f" + std::to_string(t.start_frame), kGreen),
      CropTile(w.middle, BoxAt(t, mid), tile, "middle f" + std::to_string(t.start_frame + mid), kYellow),
      CropTile(t.lost ? cv::Mat() : w.last, BoxAt(t, last), tile, "last f" + std::to_string(t.start_frame + last),
               kRed)};
  for (int i = 0; i < 3; ++i) tiles[i].copyTo(sheet(cv::Rect(i * tile.width, header, tile.width, tile.height)));

  cv::Mat path;
  cv::resize(w.first, path, cv::Size(width, path_h), 0, 0, cv::INTER_AREA);
  auto sc = [&](const cv::Rect2f& r) {
    return cv::Rect(cvRound(r.x * scale), cvRound(r.y * scale), cvRound(r.width * scale), cvRound(r.height * scale));
  };
  for (const cv::Rect& n : t.negatives) cv::rectangle(path, sc(cv::Rect2f(n)), kGrey, 1);
  std::vector<cv::Point> pts;
  for (const cv::Rect2f& b : t.boxes) {
    pts.emplace_back(cvRound((b.x + b.width / 2) * scale), cvRound((b.y + b.height / 2) * scale));
  }
  cv::rectangle(path, sc(t.boxes.front()), kGreen, 2);
  cv::rectangle(path, sc(t.boxes.back()), kRed, 2);
  cv::polylines(path, pts, false, kYellow, 2, cv::LINE_AA);
  cv::circle(path, pts.back(), 4, kRed, cv::FILLED);
  Text(path, "path on the first frame: start green, end red, failure-test neighbours grey", cv::Point(8, path_h - 10),
       0.5, kWhite);
  path.copyTo(sheet(cv::Rect(0, header + tile_h, width, path_h)));
  return sheet;
}

cv::Mat RenderWindowStrip(const std::string& sequence, const std::vector<const BootTrack*>& tracks,
                          const WindowFrames& w) {
  if (w.strip.empty()) return cv::Mat(10, 10, CV_8UC3, cv::Scalar::all(0));
  const cv::Size thumb = w.strip[0].size();
  const int cols = 3, rows = static_cast<int>((w.strip.size() + cols - 1) / cols), header = 30;
  cv::Mat out(header + rows * thumb.height, cols * thumb.width, CV_8UC3, cv::Scalar(25, 25, 25));
  char buf[200];
  int failed = 0;
  for (const BootTrack* t : tracks) failed += t->flagged ? 1 : 0;
  std::snprintf(buf, sizeof buf, "%s  window %d  frames %lld-%lld  %zu tracks, %d flagged", sequence.c_str(), w.window,
                static_cast<long long>(w.start), static_cast<long long>(w.start + w.strip_offsets.back()),
                tracks.size(), failed);
  Text(out, buf, cv::Point(8, 21), 0.55, kWhite);
  for (size_t i = 0; i < w.strip.size(); ++i) {
    cv::Mat th = w.strip[i].clone();
    const int off = w.strip_offsets[i];
    for (const BootTrack* t : tracks) {
      if (off >= static_cast<int>(t->boxes.size())) continue;
      const cv::Rect2f& b = t->boxes[static_cast<size_t>(off)];
      const cv::Rect r(cvRound(b.x * w.strip_scale), cvRound(b.y * w.strip_scale), cvRound(b.width * w.strip_scale),
                       cvRound(b.height * w.strip_scale));
      cv::rectangle(th, r, TrackColour(t->track_id), 2);
      Text(th, std::to_string(t->track_id) + (t->flagged ? "!" : ""), cv::Point(r.x, std::max(12, r.y - 3)),
           0.45, TrackColour(t->track_id));
    }
    Text(th, "f" + std::to_string(w.start + off), cv::Point(5, 16), 0.45, kWhite);
    const int c = static_cast<int>(i) % cols, rr = static_cast<int>(i) / cols;
    th.copyTo(out(cv::Rect(c * thumb.width, header + rr * thumb.height, thumb.width, thumb.height)));
  }
  return out;
}

void WriteImageAtomically(const std::string& path, const cv::Mat& image) {
  formats::PendingFile pending(path);
  bool ok = false;
  try {
    // JPEG at quality 85 (the sheets are photographs with thin lines and text: this keeps both legible at
    // about a tenth of the PNG's size); other formats with OpenCV's defaults.
    const std::vector<int> jpeg = {cv::IMWRITE_JPEG_QUALITY, kSheetJpegQuality, cv::IMWRITE_JPEG_OPTIMIZE, 1};
    const bool is_jpeg = std::filesystem::path(path).extension() == kSheetExtension;
    ok = cv::imwrite(pending.temp_path(), image, is_jpeg ? jpeg : std::vector<int>());
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write image '" + path + "': " + e.what());
  }
  if (!ok) throw std::runtime_error("cannot write image '" + path + "'");
  pending.Commit();
}

}  // namespace trajcast::bootstrap
