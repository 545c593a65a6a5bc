#include "toolchain/bootstrap/scoring.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "formats/atomic_file.h"

namespace trajcast::bootstrap {
namespace {

cv::Rect2f BoxOf(const formats::Observation& o) { return {o.cx - o.w / 2, o.cy - o.h / 2, o.w, o.h}; }

float Iou(const cv::Rect2f& a, const cv::Rect2f& b) { return BoxIou(a, b); }

nlohmann::json CheckScoreJson(const CheckScore& c) {
  return {{"tp", c.tp}, {"fp", c.fp}, {"fn", c.fn}, {"tn", c.tn}, {"judged", c.judged()},
          {"precision", c.precision_defined ? nlohmann::json(c.precision) : nlohmann::json()},
          {"recall", c.recall_defined ? nlohmann::json(c.recall) : nlohmann::json()},
          {"f1", c.f1}};
}

}  // namespace

void CheckScore::Add(bool flagged, bool truly_failed) {
  if (flagged && truly_failed) ++tp;
  if (flagged && !truly_failed) ++fp;
  if (!flagged && truly_failed) ++fn;
  if (!flagged && !truly_failed) ++tn;
}

void CheckScore::Finish() {
  precision_defined = tp + fp > 0;
  recall_defined = tp + fn > 0;
  precision = precision_defined ? static_cast<double>(tp) / (tp + fp) : 0;
  recall = recall_defined ? static_cast<double>(tp) / (tp + fn) : 0;
  f1 = precision + recall > 0 ? 2 * precision * recall / (precision + recall) : 0;
}

std::set<int64_t> ReadOppositeTrackIds(const std::string& path) {
  const std::vector<uint8_t> bytes = formats::ReadFileBytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const std::exception& e) {
    throw std::runtime_error("scene '" + path + "' is not valid JSON: " + e.what());
  }
  std::set<int64_t> ids;
  for (const char* key : {"opposite_track_ids", "failure_candidates"}) {
    if (j.contains(key) && j[key].is_array()) {
      for (const auto& v : j[key]) ids.insert(v.get<int64_t>());
    }
  }
  if (j.contains("vehicles") && j["vehicles"].is_array()) {
    for (const auto& v : j["vehicles"]) {
      bool opposite = v.value("opposite", false);
      for (const char* key : {"carriageway", "direction"}) {
        if (v.contains(key) && v[key].is_string()) {
          const std::string s = v[key].get<std::string>();
          opposite = opposite || s == "opposite" || s == "oncoming";
        }
      }
      if (!opposite) continue;
      if (v.contains("track_id")) {
        ids.insert(v["track_id"].get<int64_t>());
      } else if (v.contains("id")) {
        ids.insert(v["id"].get<int64_t>());
      } else {
        throw std::runtime_error("scene '" + path + "': an opposite-carriageway vehicle has no track_id/id");
      }
    }
  }
  return ids;
}

namespace {

// The truth boxes by id and source frame, and the output -> source frame map of the result.
class Truth {
 public:
  Truth(const BootstrapResult& result, const formats::TracksFile& truth) : result_(result) {
    for (const formats::Track& t : truth.tracks) {
      for (const formats::Observation& o : t.observations) by_id_[t.track_id][o.frame] = o;
    }
  }
  int64_t Source(int64_t out_frame) const {
    return out_frame >= 0 && out_frame < static_cast<int64_t>(result_.source_index.size())
               ? result_.source_index[static_cast<size_t>(out_frame)]
               : out_frame;
  }
  const std::map<int64_t, std::map<int64_t, formats::Observation>>& by_id() const { return by_id_; }

 private:
  const BootstrapResult& result_;
  std::map<int64_t, std::map<int64_t, formats::Observation>> by_id_;  // truth id -> frame -> observation
};

// Sum and count of the centre errors of a matched track's observations.
struct Errors {
  double sum = 0;
  int n = 0;
};

// One track: the truth vehicle it matches (largest IoU at its detection frame), its centre errors,
// and whether it truly failed (scoring.h).
TrackScore ScoreTrack(const BootTrack& t, const Truth& truth, const std::set<int64_t>& opposite, const ScoreParams& p,
                      Errors* errors) {
  TrackScore ts;
  ts.track_id = t.track_id;
  ts.flagged = t.flagged;
  ts.lost = t.lost;
  for (int c = 0; c < kNumChecks; ++c) {
    const CheckResult& cr = t.checks[static_cast<size_t>(c)];
    ts.check[static_cast<size_t>(c)] = cr.judged ? (cr.failed ? 1 : 0) : -1;
  }
  const int64_t f0 = truth.Source(t.start_frame);
  for (const auto& [id, frames] : truth.by_id()) {
    auto it = frames.find(f0);
    if (it == frames.end()) continue;
    const float iou = Iou(BoxOf(it->second), t.boxes.front());
    if (iou > ts.match_iou) ts.match_iou = iou, ts.truth_id = id;
  }
  if (ts.match_iou < p.match_iou) ts.truth_id = -1;
  if (ts.truth_id < 0) {
    ts.truly_failed = true;
    ts.why = "unmatched";
    return ts;
  }
  const auto& frames = truth.by_id().at(ts.truth_id);
  for (size_t i = 0; i < t.boxes.size(); ++i) {
    auto it = frames.find(truth.Source(t.start_frame + static_cast<int64_t>(i)));
    if (it == frames.end()) continue;
    const cv::Rect2f& b = t.boxes[i];
    const double e = std::hypot(b.x + b.width / 2 - it->second.cx, b.y + b.height / 2 - it->second.cy);
    errors->sum += e, ++errors->n;
    if (i + 1 == t.boxes.size()) ts.end_error_px = e;
  }
  ts.mean_error_px = errors->n > 0 ? errors->sum / errors->n : 0;
  const int64_t end_frame = truth.Source(t.start_frame + static_cast<int64_t>(t.boxes.size()) - 1);
  auto end = frames.find(end_frame);
  if (opposite.count(ts.truth_id) != 0) {
    ts.truly_failed = true, ts.why = "opposite carriageway";
  } else if (t.lost) {
    ts.truly_failed = true, ts.why = "tracker lost";
  } else if (end == frames.end()) {
    ts.truly_failed = true, ts.why = "vehicle gone at the end";
  } else if (ts.end_error_px > p.fail_frac * end->second.w) {
    ts.truly_failed = true, ts.why = "end error above fail_frac x width";
  }
  return ts;
}

// The track's flags against its truth: the CSV's flag, each check, and the selected checks combined.
void CountFlags(const TrackScore& ts, const FailureChecksParams& selected, Scores* s) {
  s->flag.Add(ts.flagged, ts.truly_failed);
  if (ts.lost) {
    ++s->lost;  // MIL's own loss: no check judged it
    return;
  }
  bool any = false;
  for (size_t c = 0; c < kNumChecks; ++c) {
    if (ts.check[c] < 0) continue;
    s->ran[c] = true;
    s->checks[c].Add(ts.check[c] == 1, ts.truly_failed);
    any = any || (CheckSelected(selected, static_cast<int>(c)) && ts.check[c] == 1);
  }
  s->combined.Add(any, ts.truly_failed);
}

// Every non-empty subset of the checks that ran, on the tracks not lost.
void AddCombinations(Scores* s) {
  for (unsigned mask = 1; mask < (1u << kNumChecks); ++mask) {
    bool ok = true;
    std::string name;
    for (int c = 0; c < kNumChecks; ++c) {
      if (!(mask & (1u << c))) continue;
      ok = ok && s->ran[static_cast<size_t>(c)];
      name += (name.empty() ? "" : "+") + std::string(CheckName(c));
    }
    if (!ok) continue;
    CheckScore cs;
    for (const TrackScore& ts : s->tracks) {
      if (ts.lost) continue;
      bool any = false;
      for (int c = 0; c < kNumChecks; ++c) any = any || ((mask & (1u << c)) && ts.check[static_cast<size_t>(c)] == 1);
      cs.Add(any, ts.truly_failed);
    }
    cs.Finish();
    s->combinations.emplace_back(name, cs);
  }
}

}  // namespace

Scores ScoreAgainstTruth(const BootstrapResult& result, const formats::TracksFile& truth,
                         const std::set<int64_t>& opposite, const ScoreParams& p) {
  const Truth index(result, truth);
  Scores s;
  double err_sum = 0;
  std::vector<double> track_means;
  for (const BootTrack& t : result.tracks) {
    Errors errors;
    const TrackScore ts = ScoreTrack(t, index, opposite, p, &errors);
    if (ts.truth_id >= 0) {
      ++s.matched;
      err_sum += errors.sum;
      s.observations += errors.n;
      if (errors.n > 0) track_means.push_back(ts.mean_error_px);
    }
    CountFlags(ts, result.checks, &s);
    s.tracks.push_back(ts);
  }
  s.mean_centre_error_px = s.observations > 0 ? err_sum / static_cast<double>(s.observations) : 0;
  if (!track_means.empty()) {
    std::sort(track_means.begin(), track_means.end());
    const size_t m = track_means.size();
    s.median_track_error_px = m % 2 ? track_means[m / 2] : (track_means[m / 2 - 1] + track_means[m / 2]) / 2;
  }
  s.selected = result.checks;
  for (CheckScore& c : s.checks) c.Finish();
  s.combined.Finish();
  s.flag.Finish();
  const CheckScore& kl = s.checks[kCheckKl];
  s.tp = kl.tp, s.fp = kl.fp, s.fn = kl.fn, s.tn = kl.tn;
  s.precision = kl.precision, s.recall = kl.recall, s.f1 = kl.f1;
  s.precision_defined = kl.precision_defined, s.recall_defined = kl.recall_defined;
  AddCombinations(&s);
  return s;
}

nlohmann::json ScoresToJson(const Scores& s, const ScoreParams& p) {
  nlohmann::json j;
  j["rule"] = {{"match_iou", p.match_iou}, {"fail_frac", p.fail_frac},
               {"matching", "largest IoU with a truth box at the detection frame, >= match_iou"},
               {"true_failure",
                "unmatched, or truth absent at the last frame, or end centre error > fail_frac x truth width, "
                "or opposite carriageway"}};
  j["tracks"] = s.tracks.size();
  j["matched"] = s.matched;
  j["observations"] = s.observations;
  j["mean_centre_error_px"] = s.mean_centre_error_px;
  j["median_track_error_px"] = s.median_track_error_px;
  // The paper's KL test, on the tracks it judged (MIL's own losses left out).
  j["failure_test"] = CheckScoreJson(s.checks[kCheckKl]);
  j["failure_test"]["scored_on"] = "tracks the KL test judged (MIL's own losses are in mil_lost)";
  nlohmann::json checks = nlohmann::json::object();
  for (int c = 0; c < kNumChecks; ++c) {
    if (!s.ran[static_cast<size_t>(c)]) continue;
    checks[CheckName(c)] = CheckScoreJson(s.checks[static_cast<size_t>(c)]);
    checks[CheckName(c)]["selected"] = CheckSelected(s.selected, c);
  }
  j["checks"] = checks;
  j["failure_checks"] = FailureChecksText(s.selected);
  j["combined"] = CheckScoreJson(s.combined);
  j["combined"]["checks"] = FailureChecksText(s.selected);
  nlohmann::json combos = nlohmann::json::object();
  for (const auto& [name, cs] : s.combinations) combos[name] = CheckScoreJson(cs);
  j["combinations"] = combos;
  j["mil_lost"] = {{"tracks", s.lost},
                   {"note", "MIL reported the target lost: flagged automatically, truly failed by the rule, and judged "
                            "by no check"}};
  j["flag"] = CheckScoreJson(s.flag);
  j["flag"]["scored_on"] = "all tracks: the tracks CSV's failed (any selected check, or MIL lost)";
  nlohmann::json per = nlohmann::json::array();
  for (const TrackScore& t : s.tracks) {
    per.push_back({{"track_id", t.track_id}, {"truth_id", t.truth_id}, {"match_iou", t.match_iou},
                   {"mean_error_px", t.mean_error_px}, {"end_error_px", t.end_error_px},
                   {"truly_failed", t.truly_failed}, {"why", t.why}, {"flagged", t.flagged}, {"lost", t.lost}});
    for (int c = 0; c < kNumChecks; ++c) {
      const int v = t.check[static_cast<size_t>(c)];
      per.back()[CheckName(c)] = v < 0 ? nlohmann::json() : nlohmann::json(v == 1);
    }
  }
  j["per_track"] = per;
  return j;
}

}  // namespace trajcast::bootstrap
