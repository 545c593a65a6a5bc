// The tracks CSV reader (formats/tracks_csv.h) on any text. It returns or throws
// std::runtime_error, nothing else; what it returns keeps the header's promises (finite values,
// w, h >= 0, tracks sorted by (sequence, id), frames sorted and unique); FormatTracksCsv of it
// reads back, and a second format/parse round changes nothing (no row may be lost or altered
// by the writer); SplitIntoRuns covers each observation at most once.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "formats/tracks_csv.h"
#include "fuzz/fuzz_support.h"

namespace {

using trajcast::formats::TracksFile;

void CheckPromises(const TracksFile& f) {
  for (size_t i = 0; i < f.tracks.size(); ++i) {
    const auto& t = f.tracks[i];
    FUZZ_CHECK(!t.sequence.empty());
    if (i > 0) {
      const auto& p = f.tracks[i - 1];
      FUZZ_CHECK(p.sequence < t.sequence || (p.sequence == t.sequence && p.track_id < t.track_id));
    }
    FUZZ_CHECK(std::isfinite(t.kl_positive) && std::isfinite(t.kl_negative));
    for (size_t k = 0; k < t.observations.size(); ++k) {
      const auto& o = t.observations[k];
      FUZZ_CHECK(std::isfinite(o.cx) && std::isfinite(o.cy) && std::isfinite(o.w) && std::isfinite(o.h) &&
                 std::isfinite(o.score));
      FUZZ_CHECK(o.w >= 0 && o.h >= 0);
      if (k > 0) FUZZ_CHECK(t.observations[k - 1].frame < o.frame);
    }
  }
  size_t covered = 0, total = 0;
  for (const auto& t : f.tracks) total += t.observations.size();
  for (const auto& r : trajcast::formats::SplitIntoRuns(f, 1)) {
    FUZZ_CHECK(r.track_index < f.tracks.size());
    FUZZ_CHECK(r.length >= 1 && r.first + r.length <= f.tracks[r.track_index].observations.size());
    covered += r.length;
  }
  FUZZ_CHECK(covered == total);
}

size_t Rows(const TracksFile& f) {
  size_t n = 0;
  for (const auto& t : f.tracks) n += t.observations.size();
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  TracksFile file;
  try {
    file = trajcast::formats::ParseTracksCsv(text, "fuzz.csv");
  } catch (const std::runtime_error&) {
    return 0;
  }
  CheckPromises(file);
  std::string once;
  try {
    once = trajcast::formats::FormatTracksCsv(file);
  } catch (const std::runtime_error&) {
    return 0;  // documented: sequence or class with a comma cannot be written
  }
  TracksFile back;
  try {
    back = trajcast::formats::ParseTracksCsv(once, "formatted.csv");
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "the writer's output does not read back: %s\n", e.what());
    FUZZ_CHECK(false);
  }
  FUZZ_CHECK(back.tracks.size() == file.tracks.size());
  FUZZ_CHECK(Rows(back) == Rows(file));
  CheckPromises(back);
  FUZZ_CHECK(trajcast::formats::FormatTracksCsv(back) == once);
  return 0;
}
