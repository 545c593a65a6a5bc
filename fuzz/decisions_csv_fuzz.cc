// The decisions reader (formats/decisions_csv.h) on any text: returns or throws
// std::runtime_error; every row names a track once, with a non-empty sequence, after the header;
// labels only when the file has a label column.
#include <cstddef>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "fuzz/fuzz_support.h"
#include "formats/decisions_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace rv = trajcast::formats;
  const std::string text(reinterpret_cast<const char*>(data), size);
  rv::DecisionsFile file;
  try {
    file = rv::ParseDecisionsCsv(text, "decisions.csv");
  } catch (const std::runtime_error&) {
    return 0;
  }
  std::set<std::pair<std::string, int64_t>> seen;
  for (const auto& row : file.rows) {
    FUZZ_CHECK(!row.sequence.empty());
    FUZZ_CHECK(seen.emplace(row.sequence, row.track_id).second);
    FUZZ_CHECK(row.line >= 2);
    if (!file.has_label) FUZZ_CHECK(!row.human_failed.has_value());
  }
  return 0;
}
