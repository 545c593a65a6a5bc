// The review decisions reader (today toolchain/review/review.h, moving to formats/ in issue #8)
// on any text: returns or throws std::runtime_error; every row names a track once, with a
// non-empty sequence; labels only when the file has a label column. Applying the decisions to a
// tracks file that holds exactly the decided tracks keeps + drops them all.
#include <cstddef>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "fuzz/fuzz_support.h"
#include "toolchain/review/review.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace rv = trajcast::review;
  const std::string text(reinterpret_cast<const char*>(data), size);
  rv::DecisionsFile file;
  try {
    file = rv::ParseDecisionsCsv(text, "decisions.csv");
  } catch (const std::runtime_error&) {
    return 0;
  }
  std::set<std::pair<std::string, int64_t>> seen;
  trajcast::formats::TracksFile tracks;
  for (const auto& row : file.rows) {
    FUZZ_CHECK(!row.sequence.empty());
    FUZZ_CHECK(seen.emplace(row.sequence, row.track_id).second);
    FUZZ_CHECK(row.line >= 2);
    if (!file.has_label) FUZZ_CHECK(!row.human_failed.has_value());
    trajcast::formats::Track t;
    t.sequence = row.sequence;
    t.track_id = row.track_id;
    tracks.tracks.push_back(t);
  }
  const auto applied = rv::ApplyDecisions(tracks, file, rv::UndecidedRule::kKeep, "decisions.csv", "tracks.csv");
  FUZZ_CHECK(applied.kept + applied.dropped == file.rows.size());
  FUZZ_CHECK(applied.undecided.empty());
  if (file.has_label) {  // agreement statistics stay in range whatever the labels are
    tracks.has_failed = true;
    size_t labelled = 0;
    for (size_t i = 0; i < tracks.tracks.size(); ++i) {
      tracks.tracks[i].failed = i % 3 == 0;
      labelled += file.rows[i].human_failed.has_value() ? 1 : 0;
    }
    const rv::Confusion c = rv::CompareWithLabels(tracks, file, "tracks.csv");
    FUZZ_CHECK(c.total() == static_cast<int64_t>(labelled));
    const rv::Agreement a = rv::ComputeAgreement(c);
    for (const auto& v : {a.precision, a.recall, a.f1, a.accuracy}) {
      if (v) FUZZ_CHECK(*v >= 0.0 && *v <= 1.0);
    }
    if (a.kappa) FUZZ_CHECK(*a.kappa >= -1.0 && *a.kappa <= 1.0);
  }
  return 0;
}
