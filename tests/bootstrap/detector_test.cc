#include <doctest/doctest.h>

#include <opencv2/core.hpp>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "tests/support/shared_data.h"
#include "toolchain/bootstrap/detector.h"

namespace tb = trajcast::bootstrap;

namespace {
std::string TempPath(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "trajcast_bootstrap_detector_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}
void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_SUITE("bootstrap.detector") {
  TEST_CASE("detector SPECs parse into their kind and files") {
    tb::DetectorSpec s = tb::ParseDetectorSpec("darknet:a.cfg:b.weights");
    CHECK(s.kind == tb::DetectorKind::kDarknet);
    REQUIRE(s.files.size() == 2);
    CHECK(s.files[0] == "a.cfg");
    CHECK(s.files[1] == "b.weights");
    s = tb::ParseDetectorSpec("yolofastestv2:m.onnx");
    CHECK(s.kind == tb::DetectorKind::kYoloFastestV2);
    CHECK(s.files.at(0) == "m.onnx");
    s = tb::ParseDetectorSpec("tf-faster-rcnn:g.pb:g.pbtxt");
    CHECK(s.kind == tb::DetectorKind::kTfFasterRcnn);
    CHECK(s.files.size() == 2);
    s = tb::ParseDetectorSpec("labels:/x/boxes.csv");
    CHECK(s.kind == tb::DetectorKind::kLabels);
    CHECK(s.files.at(0) == "/x/boxes.csv");
  }

  TEST_CASE("bad SPECs are rejected with a message naming the SPEC") {
    CHECK(ErrorOf([] { tb::ParseDetectorSpec("yolo:x.onnx"); }).find("unknown kind 'yolo'") != std::string::npos);
    CHECK(ErrorOf([] { tb::ParseDetectorSpec("darknet:only.cfg"); }).find("takes 2 file(s), got 1") !=
          std::string::npos);
    CHECK(ErrorOf([] { tb::ParseDetectorSpec("labels:a.csv:b.csv"); }).find("takes 1 file(s)") != std::string::npos);
    CHECK(ErrorOf([] { tb::ParseDetectorSpec("tf-faster-rcnn::g.pbtxt"); }).find("empty file name") !=
          std::string::npos);
    CHECK(ErrorOf([] { tb::ParseDetectorSpec(""); }).find("unknown kind") != std::string::npos);
  }

  TEST_CASE("missing, empty or wrong model files fail when the detector is made, naming the file") {
    const std::string missing = TempPath("does_not_exist.weights");
    std::filesystem::remove(missing);
    const std::string cfg = TempPath("bad.cfg"), empty = TempPath("empty.pb");
    WriteText(cfg, "this is not a darknet cfg\n");
    WriteText(empty, "");
    std::string e = ErrorOf([&] { tb::MakeDetector(tb::ParseDetectorSpec("darknet:" + cfg + ":" + missing), 0.2f); });
    CHECK(e.find(missing) != std::string::npos);
    CHECK(e.find("does not exist") != std::string::npos);
    e = ErrorOf([&] { tb::MakeDetector(tb::ParseDetectorSpec("tf-faster-rcnn:" + empty + ":" + cfg), 0.2f); });
    CHECK(e.find(empty) != std::string::npos);
    CHECK(e.find("is empty") != std::string::npos);
    e = ErrorOf([&] { tb::MakeDetector(tb::ParseDetectorSpec("tf-faster-rcnn:" + cfg + ":" + cfg), 0.2f); });
    CHECK(e.find("cannot load TensorFlow model") != std::string::npos);
    e = ErrorOf([&] { tb::MakeDetector(tb::ParseDetectorSpec("yolofastestv2:" + cfg), 0.2f); });
    CHECK(e.find(cfg) != std::string::npos);
    e = ErrorOf([&] { tb::MakeDetector(tb::ParseDetectorSpec("labels:" + missing), 0.2f); });
    CHECK(e.find("labels CSV") != std::string::npos);
  }

  TEST_CASE("the shared Yolo-Fastest models load and a swapped darknet pair is refused") {
    TRAJCAST_REQUIRE_SHARED_DATA(cfg, "detectors/yolo-fastest-1.1/yolo-fastest-1.1-xl.cfg");
    TRAJCAST_REQUIRE_SHARED_DATA(weights, "detectors/yolo-fastest-1.1/yolo-fastest-1.1-xl.weights");
    TRAJCAST_REQUIRE_SHARED_DATA(onnx, "detectors/yolo-fastestv2-onnx/yolo-fastestv2.onnx");
    auto d = tb::MakeDetector(tb::ParseDetectorSpec("darknet:" + cfg + ":" + weights), 0.3f);
    CHECK(d->Detect(cv::Mat(360, 640, CV_8UC3, cv::Scalar::all(90)), 0).size() < 5);
    auto v2 = tb::MakeDetector(tb::ParseDetectorSpec("yolofastestv2:" + onnx), 0.3f);
    CHECK(v2->Name().find("yolofastestv2") == 0);
    CHECK_FALSE(ErrorOf([&] { tb::MakeDetector(tb::ParseDetectorSpec("darknet:" + weights + ":" + cfg), 0.3f); })
                    .empty());
  }

  TEST_CASE("darknet rows decode to pixel boxes of the best class") {
    cv::Mat out = cv::Mat::zeros(2, 85, CV_32F);
    float* r = out.ptr<float>(0);
    r[0] = 0.5f, r[1] = 0.25f, r[2] = 0.2f, r[3] = 0.1f, r[4] = 0.9f;
    r[5 + 2] = 0.6f, r[5 + 7] = 0.8f;  // car 0.6, truck 0.8
    out.ptr<float>(1)[5 + 2] = 0.1f;   // below min_score
    const auto dets = tb::DecodeDarknet({out}, cv::Size(1000, 400), 0.3f);
    REQUIRE(dets.size() == 1);
    CHECK(dets[0].cls == "truck");
    CHECK(dets[0].score == doctest::Approx(0.8));
    CHECK(dets[0].box.x == doctest::Approx(400));
    CHECK(dets[0].box.y == doctest::Approx(80));
    CHECK(dets[0].box.width == doctest::Approx(200));
    CHECK(dets[0].box.height == doctest::Approx(40));
  }

  TEST_CASE("yolofastestv2 rows decode by grid, stride and anchor as the data README says") {
    cv::Mat out = cv::Mat::zeros(605, 95, CV_32F);
    // Stride 16: cell gx=5, gy=3 is row 3*22+5; anchor 1 (37.88 x 51.48).
    float* a = out.ptr<float>(3 * 22 + 5);
    a[4] = 0.5f, a[5] = 0.5f, a[6] = 0.5f, a[7] = 0.5f;  // tx ty tw th of anchor 1
    a[13] = 0.9f;                                         // objectness of anchor 1
    a[15 + 2] = 0.8f;                                     // car
    // Stride 32: cell gx=1, gy=2 is row 484 + 2*11 + 1; anchor 0 (126.91 x 78.23), bus.
    float* b = out.ptr<float>(484 + 2 * 11 + 1);
    b[0] = 0.25f, b[1] = 0.75f, b[2] = 0.25f, b[3] = 1.0f, b[12] = 1.0f, b[15 + 5] = 0.7f;
    const auto dets = tb::DecodeYoloFastestV2(out, cv::Size(704, 352), 0.3f);
    REQUIRE(dets.size() == 2);
    const tb::Detection& car = dets[0].cls == "car" ? dets[0] : dets[1];
    const tb::Detection& bus = dets[0].cls == "car" ? dets[1] : dets[0];
    CHECK(car.score == doctest::Approx(0.72));
    // cx = (0.5*2 - 0.5 + 5) * 16 = 88 -> x2 = 176 px; cy = (0.5*2 - 0.5 + 3) * 16 = 56.
    CHECK(car.box.x + car.box.width / 2 == doctest::Approx(176));
    CHECK(car.box.y + car.box.height / 2 == doctest::Approx(56));
    CHECK(car.box.width == doctest::Approx(2 * 37.88));
    CHECK(car.box.height == doctest::Approx(51.48));
    CHECK(bus.cls == "bus");
    // cx = (0 + 1) * 32 = 32 -> 64 px; cy = (1 + 2) * 32 = 96; w = 0.25 * 126.91 * 2; h = 4 * 78.23.
    CHECK(bus.box.x + bus.box.width / 2 == doctest::Approx(64));
    CHECK(bus.box.width == doctest::Approx(0.25 * 126.91 * 2).epsilon(1e-4));
    CHECK(bus.box.y == doctest::Approx(0));  // 96 - 2 * 78.23 < 0: clipped to the frame
    CHECK(bus.box.y + bus.box.height == doctest::Approx(96 + 2 * 78.23).epsilon(1e-4));
  }

  TEST_CASE("TF detection rows map 1-based label-map ids with gaps to COCO names") {
    CHECK(tb::CocoName91(3) == "car");
    CHECK(tb::CocoName91(6) == "bus");
    CHECK(tb::CocoName91(8) == "truck");
    CHECK(tb::CocoName91(12).empty());
    CHECK(tb::CocoName91(0).empty());
    CHECK(tb::CocoName91(90) == "toothbrush");
    CHECK(tb::CocoName80(2) == "car");
    const int sizes[4] = {1, 1, 4, 7};
    cv::Mat blob(4, sizes, CV_32F);
    const float rows[4][7] = {{0, 3, 0.9f, 0.1f, 0.2f, 0.3f, 0.6f},
                              {0, 8, 0.5f, 0.5f, 0.5f, 0.9f, 1.2f},  // truck, clipped at the bottom
                              {0, 12, 0.99f, 0, 0, 1, 1},            // unused id
                              {0, 6, 0.1f, 0, 0, 1, 1}};             // bus below min_score
    std::memcpy(blob.ptr<float>(), rows, sizeof rows);
    const auto dets = tb::DecodeTfDetections(blob, cv::Size(1000, 500), 0.3f);
    REQUIRE(dets.size() == 2);
    CHECK(dets[0].cls == "car");
    CHECK(dets[0].box.x == doctest::Approx(100));
    CHECK(dets[0].box.y == doctest::Approx(100));
    CHECK(dets[0].box.width == doctest::Approx(200));
    CHECK(dets[0].box.height == doctest::Approx(200));
    CHECK(dets[1].cls == "truck");
    CHECK(dets[1].box.y + dets[1].box.height == doctest::Approx(500));
  }

  TEST_CASE("non-maximum suppression keeps the best box of each overlapping group per class") {
    std::vector<tb::Detection> d = {{{0, 0, 100, 100}, 0.5f, "car"},
                                    {{5, 5, 100, 100}, 0.9f, "car"},
                                    {{5, 5, 100, 100}, 0.4f, "truck"},
                                    {{300, 0, 50, 50}, 0.3f, "car"}};
    const auto kept = tb::NonMaxSuppression(d, 0.45f);
    REQUIRE(kept.size() == 3);
    CHECK(kept[0].score == doctest::Approx(0.9));
  }

  TEST_CASE("a labels CSV gives boxes per frame, class and score default to car and 1") {
    const auto m = tb::ParseLabelsCsv("sequence,track_id,frame,cx,cy,w,h\ns,1,0,50,40,20,10\ns,2,0,10,10,4,4\n"
                                      "s,1,3,51,40,20,10\n",
                                      "l.csv");
    REQUIRE(m.size() == 2);
    REQUIRE(m.at(0).size() == 2);
    CHECK(m.at(0)[0].box.x == doctest::Approx(40));
    CHECK(m.at(0)[0].box.y == doctest::Approx(35));
    CHECK(m.at(0)[0].cls == "car");
    CHECK(m.at(0)[0].score == doctest::Approx(1));
    const auto s = tb::ParseLabelsCsv("frame,cx,cy,w,h,score,class\n7,1,2,3,4,0.25,truck\n", "l.csv");
    CHECK(s.at(7)[0].cls == "truck");
    CHECK(s.at(7)[0].score == doctest::Approx(0.25));
    CHECK(ErrorOf([] { tb::ParseLabelsCsv("frame,cx,cy,w\n", "l.csv"); }).find("lacks column 'h'") !=
          std::string::npos);
    CHECK(ErrorOf([] { tb::ParseLabelsCsv("frame,cx,cy,w,h\n1,2,x,4,5\n", "l.csv"); }).find("l.csv:2:") !=
          std::string::npos);
    CHECK(ErrorOf([] { tb::ParseLabelsCsv("frame,cx,cy,w,h\n1.5,2,3,4,5\n", "l.csv"); }).find("integer") !=
          std::string::npos);
  }

  TEST_CASE("the labels detector returns the boxes of the asked frame, clipped to it") {
    const std::string csv = TempPath("labels.csv");
    WriteText(csv, "frame,cx,cy,w,h,score\n2,95,50,20,20,0.9\n2,10,10,4,4,0.1\n");
    auto d = tb::MakeDetector(tb::ParseDetectorSpec("labels:" + csv), 0.2f);
    const cv::Mat frame(100, 100, CV_8UC3);
    CHECK(d->Detect(frame, 0).empty());
    const auto dets = d->Detect(frame, 2);
    REQUIRE(dets.size() == 1);
    CHECK(dets[0].box.x + dets[0].box.width == doctest::Approx(100));
  }
}
