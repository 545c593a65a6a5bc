#include "formats/decisions_csv.h"

#include <map>
#include <stdexcept>
#include <utility>

#include "formats/atomic_file.h"
#include "formats/csv.h"

namespace trajcast::formats {

DecisionsFile ParseDecisionsCsv(const std::string& text, const std::string& name) {
  enum Column { kSequence, kTrackId, kDecision, kLabel };
  CsvReader csv(text, name, {"sequence", "track_id", "decision", "label"}, 3);
  DecisionsFile file;
  std::map<std::pair<std::string, int64_t>, size_t> line_of;
  while (csv.Next()) {
    DecisionRow row;
    row.line = csv.line();
    row.sequence = std::string(csv.Field(kSequence));
    if (row.sequence.empty()) csv.Fail("column 'sequence' is empty");
    row.track_id = csv.Int(kTrackId);
    const std::string_view d = csv.Field(kDecision);
    if (d == "keep") {
      row.decision = Decision::kKeep;
    } else if (d == "drop") {
      row.decision = Decision::kDrop;
    } else {
      csv.Fail("column 'decision': '" + std::string(d) + "' is not keep or drop");
    }
    if (csv.Has(kLabel)) {
      const std::string_view l = csv.Field(kLabel);
      if (l == "failed") {
        row.human_failed = true;
      } else if (l == "ok") {
        row.human_failed = false;
      } else if (!l.empty()) {
        csv.Fail("column 'label': '" + std::string(l) + "' is not failed, ok or empty");
      }
    }
    const auto [it, inserted] = line_of.emplace(std::make_pair(row.sequence, row.track_id), row.line);
    if (!inserted) {
      csv.Fail("track " + row.sequence + "/" + std::to_string(row.track_id) + " already has a decision on line " +
               std::to_string(it->second));
    }
    file.rows.push_back(std::move(row));
  }
  file.has_label = csv.Has(kLabel);
  return file;
}

DecisionsFile ReadDecisionsCsv(const std::string& path) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  return ParseDecisionsCsv(std::string(bytes.begin(), bytes.end()), path);
}

}  // namespace trajcast::formats
