// Vehicle detectors for the bootstrap, behind one interface. SPEC strings (see ParseDetectorSpec):
//   darknet:CFG:WEIGHTS          Yolo-Fastest (cv::dnn::readNetFromDarknet, 320x320 input)
//   yolofastestv2:ONNX           Yolo-FastestV2 (cv::dnn::readNet, 352x352, decode in data README)
//   tf-faster-rcnn:PB:PBTXT      TensorFlow Object Detection API graph (readNetFromTensorflow);
//                                output [1,1,N,7] = image_id, class (1-based COCO label map), score,
//                                x1, y1, x2, y2 (0..1 of the frame)
//   labels:CSV                   boxes per frame from a CSV with columns frame,cx,cy,w,h and
//                                optionally class, score (e.g. `trajcast synth`'s boxes.csv)
// Every constructor checks and loads its files, so a bad SPEC fails before any frame is read.
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_DETECTOR_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_DETECTOR_H_

#include <opencv2/core.hpp>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace trajcast::bootstrap {

struct Detection {
  cv::Rect2f box;     // pixels of the frame given to Detect()
  float score = 0;    // class confidence in 0..1
  std::string cls;    // COCO name: "car", "bus", "truck", ...
};

enum class DetectorKind { kDarknet, kYoloFastestV2, kTfFasterRcnn, kLabels };

struct DetectorSpec {
  DetectorKind kind = DetectorKind::kDarknet;
  std::vector<std::string> files;  // darknet: cfg, weights; v2: onnx; tf: pb, pbtxt; labels: csv
};

// Parses "kind:file[:file]". Throws std::runtime_error naming the SPEC on an unknown kind or a
// wrong number of files. Does not touch the file system.
DetectorSpec ParseDetectorSpec(const std::string& spec);

class Detector {
 public:
  virtual ~Detector() = default;
  // Boxes of every class above `min_score` (the caller filters by class, size and count).
  // `frame_index` is the index the caller's frame stream gives the frame (used by labels:).
  virtual std::vector<Detection> Detect(const cv::Mat& bgr_frame, int64_t frame_index) = 0;
  virtual std::string Name() const = 0;
};

// Checks that the files exist and load; throws std::runtime_error naming the file otherwise.
std::unique_ptr<Detector> MakeDetector(const DetectorSpec& spec, float min_score);

// ---- decoders, exposed for tests on hand-made blobs ----

// COCO names: 0-based 80-class order (coco.names) and the 1-based 91-id label map of the
// TensorFlow Object Detection API (ids with gaps); "" for an unused id.
const std::string& CocoName80(int zero_based_id);
const std::string& CocoName91(int one_based_id);

// Darknet region output rows: cx, cy, w, h (0..1), objectness, 80 class scores.
std::vector<Detection> DecodeDarknet(const std::vector<cv::Mat>& outs, cv::Size frame,
                                     float min_score);
// Yolo-FastestV2 output [605 x 95] (sigmoid'ed), see the data README; input side 352.
std::vector<Detection> DecodeYoloFastestV2(const cv::Mat& out, cv::Size frame, float min_score,
                                           int input_side = 352);
// TF OD API DetectionOutput [1,1,N,7]; rows with score < min_score are dropped.
std::vector<Detection> DecodeTfDetections(const cv::Mat& out, cv::Size frame, float min_score);

// Per-class non-maximum suppression (IoU threshold), keeping the higher score.
std::vector<Detection> NonMaxSuppression(const std::vector<Detection>& dets, float iou);

// A labels: CSV parsed into boxes per frame (class "car" and score 1 when absent).
std::map<int64_t, std::vector<Detection>> ParseLabelsCsv(const std::string& text,
                                                         const std::string& name);

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_DETECTOR_H_
