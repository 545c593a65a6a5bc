// Scores a bootstrap against the truth of a synthetic scene (`trajcast synth`: truth.csv,
// scene.json), so that its figures can be cited.
//
// Matching: a recovered track is matched to the truth vehicle whose box at the track's first
// (detection) frame has the largest IoU with the track's first box, if that IoU >= match_iou;
// otherwise the track is unmatched (a false detection or a vehicle the truth does not have).
// Centre error: Euclidean distance in pixels between the track's and the matched truth's box
// centres, on every frame of the track where the truth vehicle is present; mean_centre_error_px
// averages over all such observations of all matched tracks.
// True failure (what the failure test should flag): the track is unmatched; or the matched vehicle
// is absent from the truth at the window's last frame; or the centre error at the last frame
// exceeds fail_frac x the truth box width there (the tracker has left the vehicle); or the matched
// vehicle is on the opposite carriageway according to scene.json.
// What is scored (issue #10): every failure check (failure_checks.h) on the tracks it judged, so
// a track MIL itself lost (flagged automatically, and truly failed by the rule above) is no free
// true positive for any check: MIL's losses are counted apart (`mil_lost`). `combined` = any
// selected check, on the tracks not lost; `combinations` = every non-empty subset of the checks
// that ran, on the same tracks (what the default was chosen by); `flag` = the tracks CSV's
// `failed` (combined or lost) on all tracks, the figure a user of the CSV sees.
// Frame indices of the bootstrap are mapped to source frames (--fps) before lookup in the truth.
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_SCORING_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_SCORING_H_

#include <nlohmann/json.hpp>

#include <array>
#include <set>
#include <string>
#include <vector>

#include "formats/tracks_csv.h"
#include "toolchain/bootstrap/bootstrap.h"

namespace trajcast::bootstrap {


struct TrackScore {
  int64_t track_id = 0;
  int64_t truth_id = -1;       // -1: unmatched
  double match_iou = 0;
  double mean_error_px = 0;    // over frames where the truth vehicle is present
  double end_error_px = -1;    // -1: truth absent at the last frame
  bool truly_failed = false;
  std::string why;             // reason of the true failure ("" when none)
  bool flagged = false;        // the tracks CSV's `failed` (any selected check, or lost)
  bool lost = false;           // MIL reported the target lost
  std::array<int, kNumChecks> check = {-1, -1, -1, -1};  // per check: -1 not judged, 0 ok, 1 failed
};

// Flagged against truly failed, on the tracks counted.
struct CheckScore {
  int tp = 0, fp = 0, fn = 0, tn = 0;
  double precision = 0, recall = 0, f1 = 0;  // 0 when undefined, see *_defined
  bool precision_defined = false, recall_defined = false;
  void Add(bool flagged, bool truly_failed);
  void Finish();
  int judged() const { return tp + fp + fn + tn; }
};

struct Scores {
  std::vector<TrackScore> tracks;
  int matched = 0;
  double mean_centre_error_px = 0;      // all matched observations
  double median_track_error_px = 0;     // median over matched tracks of their mean
  int64_t observations = 0;
  // The paper's KL test on the tracks it judged (= checks[kCheckKl]; JSON "failure_test").
  int tp = 0, fp = 0, fn = 0, tn = 0;
  double precision = 0, recall = 0, f1 = 0;  // NaN-free: 0 when undefined, see *_defined
  bool precision_defined = false, recall_defined = false;
  FailureChecksParams selected;                  // which checks the flag combines
  std::array<bool, kNumChecks> ran = {false, false, false, false};  // judged at least one track
  std::array<CheckScore, kNumChecks> checks;     // each check on the tracks it judged
  CheckScore combined;                           // any selected check, tracks not lost
  CheckScore flag;                               // `failed` on all tracks (lost ones included)
  std::vector<std::pair<std::string, CheckScore>> combinations;  // "kl+static" -> score
  int lost = 0;                                  // tracks MIL lost (truly failed by the rule)
};

// Ids of truth vehicles on the opposite carriageway, read from scene.json. Accepted forms: a
// top-level array "opposite_track_ids" or "failure_candidates" (`trajcast synth`), or "vehicles": [{"track_id"|"id": N, and "opposite": true
// or "carriageway"|"direction": "opposite"|"oncoming"}]. Throws naming the file if unreadable.
std::set<int64_t> ReadOppositeTrackIds(const std::string& scene_json_path);

Scores ScoreAgainstTruth(const BootstrapResult& result, const formats::TracksFile& truth,
                         const std::set<int64_t>& opposite, const ScoreParams& p);

nlohmann::json ScoresToJson(const Scores& s, const ScoreParams& p);

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_SCORING_H_
