#include "toolchain/bootstrap/detector.h"

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "formats/atomic_file.h"

namespace trajcast::bootstrap {
namespace {

const std::vector<std::string>& Coco80() {
  static const std::vector<std::string> names = {
      "person", "bicycle", "car", "motorbike", "aeroplane", "bus", "train", "truck", "boat",
      "traffic light", "fire hydrant", "stop sign", "parking meter", "bench", "bird", "cat", "dog",
      "horse", "sheep", "cow", "elephant", "bear", "zebra", "giraffe", "backpack", "umbrella",
      "handbag", "tie", "suitcase", "frisbee", "skis", "snowboard", "sports ball", "kite",
      "baseball bat", "baseball glove", "skateboard", "surfboard", "tennis racket", "bottle",
      "wine glass", "cup", "fork", "knife", "spoon", "bowl", "banana", "apple", "sandwich", "orange",
      "broccoli", "carrot", "hot dog", "pizza", "donut", "cake", "chair", "sofa", "pottedplant",
      "bed", "diningtable", "toilet", "tvmonitor", "laptop", "mouse", "remote", "keyboard",
      "cell phone", "microwave", "oven", "toaster", "sink", "refrigerator", "book", "clock", "vase",
      "scissors", "teddy bear", "hair drier", "toothbrush"};
  return names;
}

// The TF OD API's mscoco_label_map: 90 ids, 1-based, 10 of them unused. Names are spelled as in
// coco.names so that --classes means the same for every detector.
const std::vector<std::string>& Coco91() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n(91);
    const int ids[80] = {1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 13, 14, 15, 16, 17,
                         18, 19, 20, 21, 22, 23, 24, 25, 27, 28, 31, 32, 33, 34, 35, 36,
                         37, 38, 39, 40, 41, 42, 43, 44, 46, 47, 48, 49, 50, 51, 52, 53,
                         54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64, 65, 67, 70, 72, 73,
                         74, 75, 76, 77, 78, 79, 80, 81, 82, 84, 85, 86, 87, 88, 89, 90};
    for (int i = 0; i < 80; ++i) n[ids[i]] = Coco80()[i];
    return n;
  }();
  return names;
}

const std::string kEmpty;

void RequireFile(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw std::runtime_error("detector " + what + " '" + path + "' does not exist or is not a file");
  }
  if (std::filesystem::file_size(path, ec) == 0) {
    throw std::runtime_error("detector " + what + " '" + path + "' is empty");
  }
}

cv::Rect2f ClipToFrame(cv::Rect2f r, cv::Size frame) {
  return r & cv::Rect2f(0, 0, static_cast<float>(frame.width), static_cast<float>(frame.height));
}

// Runs one forward pass on a grey image so that a model whose graph loads but cannot run (wrong
// file pairing, unsupported layer) fails now, naming the model, rather than at the first window.
void ProbeNet(cv::dnn::Net& net, const cv::Mat& blob, const std::string& name,
              std::vector<cv::Mat>* outs) {
  try {
    net.setInput(blob);
    net.forward(*outs, net.getUnconnectedOutLayersNames());
  } catch (const cv::Exception& e) {
    throw std::runtime_error("detector '" + name + "' loads but cannot run: " + e.what());
  }
}

class DarknetDetector final : public Detector {
 public:
  DarknetDetector(const std::string& cfg, const std::string& weights, float min_score)
      : name_("darknet:" + cfg + ":" + weights), min_score_(min_score) {
    RequireFile(cfg, "darknet cfg");
    RequireFile(weights, "darknet weights");
    try {
      net_ = cv::dnn::readNetFromDarknet(cfg, weights);
    } catch (const cv::Exception& e) {
      throw std::runtime_error("cannot load darknet model '" + cfg + "' / '" + weights + "': " + e.what());
    }
    if (net_.empty()) throw std::runtime_error("cannot load darknet model '" + cfg + "'");
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    std::vector<cv::Mat> outs;
    ProbeNet(net_, Blob(cv::Mat(kSide, kSide, CV_8UC3, cv::Scalar::all(127))), name_, &outs);
    for (const cv::Mat& o : outs) {
      if (o.dims != 2 || o.cols != 85) {
        throw std::runtime_error("darknet model '" + cfg + "' is not an 80-class COCO YOLO (output has " +
                                 std::to_string(o.cols) + " columns, expected 85)");
      }
    }
  }
  std::vector<Detection> Detect(const cv::Mat& frame, int64_t) override {
    std::vector<cv::Mat> outs;
    net_.setInput(Blob(frame));
    net_.forward(outs, net_.getUnconnectedOutLayersNames());
    return DecodeDarknet(outs, frame.size(), min_score_);
  }
  std::string Name() const override { return name_; }

 private:
  static constexpr int kSide = 320;
  static cv::Mat Blob(const cv::Mat& frame) {
    return cv::dnn::blobFromImage(frame, 1 / 255.0, cv::Size(kSide, kSide), cv::Scalar(), true, false);
  }
  std::string name_;
  float min_score_;
  cv::dnn::Net net_;
};

class YoloFastestV2Detector final : public Detector {
 public:
  YoloFastestV2Detector(const std::string& onnx, float min_score)
      : name_("yolofastestv2:" + onnx), min_score_(min_score) {
    RequireFile(onnx, "ONNX model");
    try {
      net_ = cv::dnn::readNet(onnx);
    } catch (const cv::Exception& e) {
      throw std::runtime_error("cannot load ONNX model '" + onnx + "': " + e.what());
    }
    if (net_.empty()) throw std::runtime_error("cannot load ONNX model '" + onnx + "'");
    std::vector<cv::Mat> outs;
    ProbeNet(net_, Blob(cv::Mat(kSide, kSide, CV_8UC3, cv::Scalar::all(127))), name_, &outs);
    if (outs.size() != 1 || outs[0].total() != 605u * 95u) {
      throw std::runtime_error("ONNX model '" + onnx +
                               "' is not Yolo-FastestV2 COCO (expected one 605x95 output)");
    }
  }
  std::vector<Detection> Detect(const cv::Mat& frame, int64_t) override {
    std::vector<cv::Mat> outs;
    net_.setInput(Blob(frame));
    net_.forward(outs, net_.getUnconnectedOutLayersNames());
    return DecodeYoloFastestV2(outs[0].reshape(1, 605), frame.size(), min_score_, kSide);
  }
  std::string Name() const override { return name_; }

 private:
  static constexpr int kSide = 352;
  static cv::Mat Blob(const cv::Mat& frame) {
    return cv::dnn::blobFromImage(frame, 1 / 255.0, cv::Size(kSide, kSide), cv::Scalar(), false, false);
  }
  std::string name_;
  float min_score_;
  cv::dnn::Net net_;
};

class TfDetector final : public Detector {
 public:
  TfDetector(const std::string& pb, const std::string& pbtxt, float min_score)
      : name_("tf-faster-rcnn:" + pb + ":" + pbtxt), min_score_(min_score) {
    RequireFile(pb, "TensorFlow frozen graph");
    RequireFile(pbtxt, "TensorFlow graph text");
    try {
      net_ = cv::dnn::readNetFromTensorflow(pb, pbtxt);
    } catch (const cv::Exception& e) {
      throw std::runtime_error("cannot load TensorFlow model '" + pb + "' / '" + pbtxt + "': " + e.what());
    }
    if (net_.empty()) throw std::runtime_error("cannot load TensorFlow model '" + pb + "'");
  }
  std::vector<Detection> Detect(const cv::Mat& frame, int64_t) override {
    // Faster R-CNN graphs from the OD API take the frame at its own size (they resize inside).
    net_.setInput(cv::dnn::blobFromImage(frame, 1.0, cv::Size(), cv::Scalar(), true, false));
    cv::Mat out = net_.forward();
    return DecodeTfDetections(out, frame.size(), min_score_);
  }
  std::string Name() const override { return name_; }

 private:
  std::string name_;
  float min_score_;
  cv::dnn::Net net_;
};

class LabelsDetector final : public Detector {
 public:
  LabelsDetector(const std::string& csv, float min_score) : name_("labels:" + csv) {
    RequireFile(csv, "labels CSV");
    const std::vector<uint8_t> bytes = formats::ReadFileBytes(csv);
    boxes_ = ParseLabelsCsv(std::string(bytes.begin(), bytes.end()), csv);
    for (auto& [frame, dets] : boxes_) {
      dets.erase(std::remove_if(dets.begin(), dets.end(),
                                [&](const Detection& d) { return d.score < min_score; }),
                 dets.end());
    }
  }
  std::vector<Detection> Detect(const cv::Mat& frame, int64_t frame_index) override {
    auto it = boxes_.find(frame_index);
    if (it == boxes_.end()) return {};
    std::vector<Detection> out;
    for (Detection d : it->second) {
      d.box = ClipToFrame(d.box, frame.size());
      if (d.box.area() > 0) out.push_back(d);
    }
    return out;
  }
  std::string Name() const override { return name_; }

 private:
  std::string name_;
  std::map<int64_t, std::vector<Detection>> boxes_;
};

std::vector<std::string> SplitColons(const std::string& s) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t p = s.find(':', start);
    parts.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return parts;
}

}  // namespace

const std::string& CocoName80(int id) {
  return id >= 0 && id < 80 ? Coco80()[static_cast<size_t>(id)] : kEmpty;
}
const std::string& CocoName91(int id) {
  return id >= 0 && id <= 90 ? Coco91()[static_cast<size_t>(id)] : kEmpty;
}

DetectorSpec ParseDetectorSpec(const std::string& spec) {
  const std::vector<std::string> parts = SplitColons(spec);
  DetectorSpec out;
  size_t want = 0;
  const std::string& kind = parts[0];
  if (kind == "darknet") {
    out.kind = DetectorKind::kDarknet, want = 2;
  } else if (kind == "yolofastestv2") {
    out.kind = DetectorKind::kYoloFastestV2, want = 1;
  } else if (kind == "tf-faster-rcnn") {
    out.kind = DetectorKind::kTfFasterRcnn, want = 2;
  } else if (kind == "labels") {
    out.kind = DetectorKind::kLabels, want = 1;
  } else {
    throw std::runtime_error("detector SPEC '" + spec +
                             "': unknown kind '" + kind +
                             "' (expected darknet:CFG:WEIGHTS, yolofastestv2:ONNX, "
                             "tf-faster-rcnn:PB:PBTXT or labels:CSV)");
  }
  if (parts.size() != want + 1) {
    throw std::runtime_error("detector SPEC '" + spec + "': '" + kind + "' takes " +
                             std::to_string(want) + " file(s), got " + std::to_string(parts.size() - 1));
  }
  for (size_t i = 1; i < parts.size(); ++i) {
    if (parts[i].empty()) throw std::runtime_error("detector SPEC '" + spec + "': empty file name");
    out.files.push_back(parts[i]);
  }
  return out;
}

std::unique_ptr<Detector> MakeDetector(const DetectorSpec& spec, float min_score) {
  switch (spec.kind) {
    case DetectorKind::kDarknet:
      return std::make_unique<DarknetDetector>(spec.files.at(0), spec.files.at(1), min_score);
    case DetectorKind::kYoloFastestV2:
      return std::make_unique<YoloFastestV2Detector>(spec.files.at(0), min_score);
    case DetectorKind::kTfFasterRcnn:
      return std::make_unique<TfDetector>(spec.files.at(0), spec.files.at(1), min_score);
    case DetectorKind::kLabels:
      return std::make_unique<LabelsDetector>(spec.files.at(0), min_score);
  }
  throw std::logic_error("unknown detector kind");
}

std::vector<Detection> DecodeDarknet(const std::vector<cv::Mat>& outs, cv::Size frame, float min_score) {
  std::vector<Detection> dets;
  const float fw = static_cast<float>(frame.width), fh = static_cast<float>(frame.height);
  for (const cv::Mat& o : outs) {
    CV_Assert(o.type() == CV_32F && o.cols >= 6);
    for (int r = 0; r < o.rows; ++r) {
      const float* row = o.ptr<float>(r);
      int best = -1;
      float best_score = 0;
      for (int c = 5; c < o.cols; ++c) {
        if (row[c] > best_score) best_score = row[c], best = c - 5;
      }
      if (best < 0 || best_score < min_score) continue;
      const cv::Rect2f box((row[0] - row[2] / 2) * fw, (row[1] - row[3] / 2) * fh, row[2] * fw, row[3] * fh);
      const cv::Rect2f clipped = ClipToFrame(box, frame);
      if (clipped.area() <= 0) continue;
      dets.push_back({clipped, best_score, CocoName80(best)});
    }
  }
  return dets;
}

std::vector<Detection> DecodeYoloFastestV2(const cv::Mat& out, cv::Size frame, float min_score,
                                           int input_side) {
  CV_Assert(out.type() == CV_32F && out.rows == 605 && out.cols == 95);
  static const float kAnchors[2][3][2] = {{{12.64f, 19.39f}, {37.88f, 51.48f}, {55.71f, 138.31f}},
                                          {{126.91f, 78.23f}, {131.57f, 214.55f}, {279.92f, 258.87f}}};
  const float sx = static_cast<float>(frame.width) / static_cast<float>(input_side);
  const float sy = static_cast<float>(frame.height) / static_cast<float>(input_side);
  std::vector<Detection> dets;
  for (int r = 0; r < out.rows; ++r) {
    const int level = r < 484 ? 0 : 1;
    const int grid = level == 0 ? 22 : 11;
    const float stride = level == 0 ? 16.f : 32.f;
    const int cell = level == 0 ? r : r - 484;
    const float gx = static_cast<float>(cell % grid), gy = static_cast<float>(cell / grid);
    const float* row = out.ptr<float>(r);
    int best = 0;
    for (int c = 1; c < 80; ++c) {
      if (row[15 + c] > row[15 + best]) best = c;
    }
    for (int a = 0; a < 3; ++a) {
      const float score = row[12 + a] * row[15 + best];
      if (score < min_score) continue;
      const float cx = (row[4 * a] * 2 - 0.5f + gx) * stride;
      const float cy = (row[4 * a + 1] * 2 - 0.5f + gy) * stride;
      const float w = std::pow(row[4 * a + 2] * 2, 2.f) * kAnchors[level][a][0];
      const float h = std::pow(row[4 * a + 3] * 2, 2.f) * kAnchors[level][a][1];
      const cv::Rect2f box((cx - w / 2) * sx, (cy - h / 2) * sy, w * sx, h * sy);
      const cv::Rect2f clipped = ClipToFrame(box, frame);
      if (clipped.area() <= 0) continue;
      dets.push_back({clipped, score, CocoName80(best)});
    }
  }
  return dets;
}

std::vector<Detection> DecodeTfDetections(const cv::Mat& out, cv::Size frame, float min_score) {
  CV_Assert(out.type() == CV_32F && out.total() % 7 == 0);
  const cv::Mat rows = out.reshape(1, static_cast<int>(out.total() / 7));
  const float fw = static_cast<float>(frame.width), fh = static_cast<float>(frame.height);
  std::vector<Detection> dets;
  for (int r = 0; r < rows.rows; ++r) {
    const float* d = rows.ptr<float>(r);
    const float score = d[2];
    if (!(score >= min_score)) continue;
    const int id = static_cast<int>(std::lround(d[1]));
    const std::string& name = CocoName91(id);
    if (name.empty()) continue;  // background (0) or an unused id
    const cv::Rect2f box(d[3] * fw, d[4] * fh, (d[5] - d[3]) * fw, (d[6] - d[4]) * fh);
    const cv::Rect2f clipped = ClipToFrame(box, frame);
    if (clipped.area() <= 0) continue;
    dets.push_back({clipped, score, name});
  }
  return dets;
}

std::vector<Detection> NonMaxSuppression(const std::vector<Detection>& dets, float iou) {
  std::vector<size_t> order(dets.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return dets[a].score > dets[b].score; });
  std::vector<Detection> kept;
  for (size_t i : order) {
    bool suppressed = false;
    for (const Detection& k : kept) {
      if (k.cls != dets[i].cls) continue;
      const float inter = (k.box & dets[i].box).area();
      const float uni = k.box.area() + dets[i].box.area() - inter;
      if (uni > 0 && inter / uni > iou) {
        suppressed = true;
        break;
      }
    }
    if (!suppressed) kept.push_back(dets[i]);
  }
  return kept;
}

std::map<int64_t, std::vector<Detection>> ParseLabelsCsv(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream s(l);
    while (std::getline(s, cell, ',')) {
      while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
      while (!cell.empty() && cell.front() == ' ') cell.erase(cell.begin());
      cells.push_back(cell);
    }
    return cells;
  };
  if (!std::getline(in, line)) throw std::runtime_error(name + ": empty labels file (no header)");
  const std::vector<std::string> header = split(line);
  auto col = [&](const std::string& n) {
    auto it = std::find(header.begin(), header.end(), n);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  };
  const int c_frame = col("frame"), c_cx = col("cx"), c_cy = col("cy"), c_w = col("w"), c_h = col("h");
  const int c_cls = col("class"), c_score = col("score");
  for (const char* need : {"frame", "cx", "cy", "w", "h"}) {
    if (col(need) < 0) throw std::runtime_error(name + ":1: labels header lacks column '" + need + "'");
  }
  std::map<int64_t, std::vector<Detection>> out;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = split(line);
    const std::string where = name + ":" + std::to_string(line_no) + ": ";
    if (cells.size() != header.size()) {
      throw std::runtime_error(where + "expected " + std::to_string(header.size()) + " cells, got " +
                               std::to_string(cells.size()));
    }
    auto number = [&](int c) {
      const std::string& s = cells[static_cast<size_t>(c)];
      size_t used = 0;
      double v = 0;
      try {
        v = std::stod(s, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != s.size() || s.empty() || !std::isfinite(v)) {
        throw std::runtime_error(where + "'" + header[static_cast<size_t>(c)] + "' is not a finite number: '" + s + "'");
      }
      return v;
    };
    const double frame = number(c_frame);
    if (frame != std::floor(frame)) throw std::runtime_error(where + "frame is not an integer");
    const float cx = static_cast<float>(number(c_cx)), cy = static_cast<float>(number(c_cy));
    const float w = static_cast<float>(number(c_w)), h = static_cast<float>(number(c_h));
    if (w < 0 || h < 0) throw std::runtime_error(where + "negative box size");
    Detection d;
    d.box = cv::Rect2f(cx - w / 2, cy - h / 2, w, h);
    d.score = c_score >= 0 ? static_cast<float>(number(c_score)) : 1.0f;
    d.cls = c_cls >= 0 && !cells[static_cast<size_t>(c_cls)].empty() ? cells[static_cast<size_t>(c_cls)] : "car";
    out[static_cast<int64_t>(frame)].push_back(d);
  }
  return out;
}

}  // namespace trajcast::bootstrap
