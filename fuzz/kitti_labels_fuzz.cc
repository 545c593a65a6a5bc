// The KITTI tracking-label reader (formats/kitti_labels.h) on any text: returns or throws
// std::runtime_error; every observation it makes is finite with w, h >= 0 and a frame >= 0;
// frames within a track are sorted and unique; the class column is one of the selected classes.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "formats/kitti_labels.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  trajcast::formats::TracksFile out;
  try {
    trajcast::formats::ParseKittiLabels(text, "0001", "0001.txt", trajcast::formats::DefaultKittiClasses(), &out);
  } catch (const std::runtime_error&) {
    return 0;
  }
  FUZZ_CHECK(out.has_class);
  for (size_t i = 0; i < out.tracks.size(); ++i) {
    const auto& t = out.tracks[i];
    FUZZ_CHECK(t.sequence == "0001");
    FUZZ_CHECK(t.cls == "car" || t.cls == "van" || t.cls == "truck");
    FUZZ_CHECK(t.track_id >= 0);
    if (i > 0) FUZZ_CHECK(out.tracks[i - 1].track_id < t.track_id);
    for (size_t k = 0; k < t.observations.size(); ++k) {
      const auto& o = t.observations[k];
      FUZZ_CHECK(o.frame >= 0);
      FUZZ_CHECK(std::isfinite(o.cx) && std::isfinite(o.cy) && std::isfinite(o.w) && std::isfinite(o.h));
      FUZZ_CHECK(o.w >= 0 && o.h >= 0);
      if (k > 0) FUZZ_CHECK(t.observations[k - 1].frame < o.frame);
    }
  }
  return 0;
}
