// trajcast review: decisions.csv parsing and its errors, applying decisions, and the agreement
// statistics against hand-computed values (including kappa's edge cases).
#include <doctest/doctest.h>

#include <stdexcept>
#include <string>

#include "formats/tracks_csv.h"
#include "formats/decisions_csv.h"
#include "toolchain/review/agreement.h"
#include "toolchain/review/apply_decisions.h"

using namespace trajcast::review;
using trajcast::formats::ParseDecisionsCsv;
using trajcast::formats::ParseTracksCsv;

namespace {

const char* const kTracks =
    "sequence,track_id,frame,cx,cy,w,h,failed\n"
    "a,1,0,10,10,5,5,0\n"
    "a,1,1,11,10,5,5,0\n"
    "a,2,0,20,10,5,5,1\n"
    "a,3,0,30,10,5,5,1\n"
    "b,1,0,40,10,5,5,0\n";

Confusion Table(int64_t tp, int64_t fp, int64_t fn, int64_t tn) {
  Confusion c;
  c.tp = tp;
  c.fp = fp;
  c.fn = fn;
  c.tn = tn;
  return c;
}

}  // namespace

TEST_SUITE("review.agreement") {
  TEST_CASE("precision, recall, F1, accuracy and kappa match hand-computed values") {
    // TP 5, FP 1, FN 2, TN 12: pe = (6*7 + 14*13) / 400 = 0.56, po = 0.85, kappa = 0.29 / 0.44.
    const Agreement a = ComputeAgreement(Table(5, 1, 2, 12));
    CHECK(*a.precision == doctest::Approx(5.0 / 6));
    CHECK(*a.recall == doctest::Approx(5.0 / 7));
    CHECK(*a.f1 == doctest::Approx(10.0 / 13));
    CHECK(*a.accuracy == doctest::Approx(0.85));
    CHECK(*a.kappa == doctest::Approx(0.29 / 0.44));
  }

  TEST_CASE("kappa matches the textbook example (20, 5, 10, 15 gives 0.4)") {
    const Agreement a = ComputeAgreement(Table(20, 5, 10, 15));
    CHECK(*a.kappa == doctest::Approx(0.4));
    CHECK(*a.accuracy == doctest::Approx(0.7));
  }

  TEST_CASE("perfect agreement with both classes gives kappa 1") {
    const Agreement a = ComputeAgreement(Table(3, 0, 0, 4));
    CHECK(*a.kappa == doctest::Approx(1.0));
    CHECK(*a.precision == 1.0);
    CHECK(*a.recall == 1.0);
    CHECK(*a.f1 == 1.0);
  }

  TEST_CASE("when both raters put every track in one class, kappa is undefined") {
    const Agreement all_failed = ComputeAgreement(Table(5, 0, 0, 0));
    CHECK_FALSE(all_failed.kappa.has_value());
    CHECK(*all_failed.precision == 1.0);
    CHECK(*all_failed.accuracy == 1.0);
    const Agreement all_ok = ComputeAgreement(Table(0, 0, 0, 6));
    CHECK_FALSE(all_ok.kappa.has_value());
    CHECK_FALSE(all_ok.precision.has_value());  // no positive predictions: 0/0
    CHECK_FALSE(all_ok.recall.has_value());     // no positive labels: 0/0
    CHECK_FALSE(all_ok.f1.has_value());
    CHECK(*all_ok.accuracy == 1.0);
  }

  TEST_CASE("when only one rater uses a single class, kappa is 0") {
    const Agreement a = ComputeAgreement(Table(3, 2, 0, 0));  // the test flags everything
    CHECK(*a.kappa == doctest::Approx(0.0));
    CHECK(*a.precision == doctest::Approx(0.6));
    CHECK(*a.recall == 1.0);
  }

  TEST_CASE("complete disagreement gives a negative kappa and zero precision and recall") {
    const Agreement a = ComputeAgreement(Table(0, 2, 3, 0));  // pe = 12/25, po = 0
    CHECK(*a.kappa == doctest::Approx(-(12.0 / 25) / (13.0 / 25)));
    CHECK(*a.precision == 0.0);
    CHECK(*a.recall == 0.0);
    CHECK(*a.f1 == 0.0);
  }

  TEST_CASE("no labelled tracks leaves every statistic undefined") {
    const Agreement a = ComputeAgreement(Table(0, 0, 0, 0));
    CHECK_FALSE(a.kappa.has_value());
    CHECK_FALSE(a.accuracy.has_value());
    CHECK_FALSE(a.f1.has_value());
  }

  TEST_CASE("labels are compared with the automatic failed flag, track by track") {
    const auto tracks = ParseTracksCsv(kTracks, "t.csv");
    const auto d = ParseDecisionsCsv(
        "sequence,track_id,decision,label\n"
        "a,1,keep,ok\n"       // auto 0, human ok: TN
        "a,2,drop,failed\n"   // auto 1, human failed: TP
        "a,3,keep,ok\n"       // auto 1, human ok: FP
        "b,1,drop,failed\n",  // auto 0, human failed: FN
        "d.csv");
    const Confusion c = CompareWithLabels(tracks, d, "t.csv");
    CHECK(c.tp == 1);
    CHECK(c.fp == 1);
    CHECK(c.fn == 1);
    CHECK(c.tn == 1);
    const std::string json = SummaryJson(ApplyDecisions(tracks, d, UndecidedRule::kKeep, "d.csv", "t.csv"),
                                         UndecidedRule::kKeep, ComputeAgreement(c));
    CHECK(json.find("\"kappa\": 0.0") != std::string::npos);
    CHECK(json.find("\"tp\": 1") != std::string::npos);
    CHECK(json.find("\"dropped\": 2") != std::string::npos);
  }

  TEST_CASE("a track the tracker lost is left out of the table: no free true positive") {
    // Track a/2 is flagged because MIL lost it (lost = 1); a person labels it failed too.
    const auto tracks = ParseTracksCsv(
        "sequence,track_id,frame,cx,cy,w,h,failed,lost\n"
        "a,1,0,10,10,5,5,0,0\n"
        "a,2,0,20,10,5,5,1,1\n"
        "a,3,0,30,10,5,5,1,0\n",
        "t.csv");
    const auto d = ParseDecisionsCsv(
        "sequence,track_id,decision,label\n"
        "a,1,keep,ok\n"       // TN
        "a,2,drop,failed\n"   // MIL's own loss: not a TP
        "a,3,drop,failed\n",  // TP
        "d.csv");
    const Confusion c = CompareWithLabels(tracks, d, "t.csv");
    CHECK(c.tp == 1);
    CHECK(c.tn == 1);
    CHECK(c.total() == 2);
    CHECK(c.mil_lost == 1);
    CHECK(c.mil_lost_human_failed == 1);
    const std::string json = SummaryJson(ApplyDecisions(tracks, d, UndecidedRule::kKeep, "d.csv", "t.csv"),
                                         UndecidedRule::kKeep, ComputeAgreement(c));
    CHECK(json.find("\"mil_lost\"") != std::string::npos);
  }

  TEST_CASE("labels without a failed column in the tracks are an error naming the tracks file") {
    const auto tracks = ParseTracksCsv("sequence,track_id,frame,cx,cy,w,h\na,1,0,1,1,1,1\n", "nofail.csv");
    const auto d = ParseDecisionsCsv("sequence,track_id,decision,label\na,1,keep,ok\n", "d.csv");
    CHECK_THROWS_WITH_AS(CompareWithLabels(tracks, d, "nofail.csv"), doctest::Contains("nofail.csv"), std::runtime_error);
  }
}

TEST_SUITE("review.decisions") {
  TEST_CASE("keep and drop decisions are applied and undecided tracks follow the rule") {
    const auto tracks = ParseTracksCsv(kTracks, "t.csv");
    const auto d = ParseDecisionsCsv("# reviewed by hand\nsequence,track_id,decision\na,2,drop\n\na,1,keep\n", "d.csv");
    const ApplyResult keep = ApplyDecisions(tracks, d, UndecidedRule::kKeep, "d.csv", "t.csv");
    CHECK(keep.kept == 3);
    CHECK(keep.dropped == 1);
    REQUIRE(keep.undecided.size() == 2);
    CHECK(keep.undecided[0] == std::make_pair(std::string("a"), int64_t{3}));
    CHECK(keep.undecided[1] == std::make_pair(std::string("b"), int64_t{1}));
    REQUIRE(keep.clean.tracks.size() == 3);
    CHECK(keep.clean.tracks[0].track_id == 1);
    CHECK(keep.clean.tracks[0].observations.size() == 2);
    CHECK(keep.clean.tracks[1].track_id == 3);
    CHECK(keep.clean.has_failed);
    CHECK(trajcast::formats::FormatTracksCsv(keep.clean).find("a,2,") == std::string::npos);
    const ApplyResult drop = ApplyDecisions(tracks, d, UndecidedRule::kDrop, "d.csv", "t.csv");
    CHECK(drop.kept == 1);
    CHECK(drop.dropped == 3);
  }

  TEST_CASE("columns may come in any order and labels may be empty") {
    const auto d = ParseDecisionsCsv("decision,label,track_id,sequence\r\ndrop,failed,2,a\r\nkeep,,1,a\r\n", "d.csv");
    REQUIRE(d.rows.size() == 2);
    CHECK(d.has_label);
    CHECK(d.rows[0].decision == Decision::kDrop);
    CHECK(d.rows[0].human_failed == true);
    CHECK_FALSE(d.rows[1].human_failed.has_value());
    CHECK(d.rows[1].line == 3);
  }

  TEST_CASE("a bad decision value is an error naming the file and line") {
    CHECK_THROWS_WITH_AS(ParseDecisionsCsv("sequence,track_id,decision\na,1,keep\na,2,maybe\n", "d.csv"),
                         "d.csv:3: column 'decision': 'maybe' is not keep or drop", std::runtime_error);
    CHECK_THROWS_WITH_AS(ParseDecisionsCsv("sequence,track_id,decision\na,1,Keep\n", "d.csv"),
                         doctest::Contains("d.csv:2:"), std::runtime_error);
  }

  TEST_CASE("a duplicate decision is an error naming both lines") {
    CHECK_THROWS_WITH_AS(ParseDecisionsCsv("sequence,track_id,decision\na,1,keep\nb,1,keep\na,1,drop\n", "d.csv"),
                         "d.csv:4: track a/1 already has a decision on line 2", std::runtime_error);
  }

  TEST_CASE("a decision on an unknown track is an error naming the file and line") {
    const auto tracks = ParseTracksCsv(kTracks, "t.csv");
    const auto d = ParseDecisionsCsv("sequence,track_id,decision\na,1,keep\na,9,drop\n", "d.csv");
    CHECK_THROWS_WITH_AS(ApplyDecisions(tracks, d, UndecidedRule::kKeep, "d.csv", "t.csv"),
                         "d.csv:3: track a/9 is not in t.csv", std::runtime_error);
  }

  TEST_CASE("malformed decision files are errors naming the file and line") {
    CHECK_THROWS_WITH_AS(ParseDecisionsCsv("sequence,track_id\na,1\n", "d.csv"),
                         "d.csv:1: header lacks the required column 'decision'", std::runtime_error);
    CHECK_THROWS_WITH_AS(ParseDecisionsCsv("sequence,track_id,decision,verdict\n", "d.csv"),
                         doctest::Contains("d.csv:1: unknown column 'verdict'"), std::runtime_error);
    CHECK_THROWS_WITH_AS(ParseDecisionsCsv("sequence,track_id,decision\na,1\n", "d.csv"),
                         "d.csv:2: expected 3 fields, found 2", std::runtime_error);
    CHECK_THROWS_WITH_AS(ParseDecisionsCsv("sequence,track_id,decision\na,x1,keep\n", "d.csv"),
                         "d.csv:2: column 'track_id': 'x1' is not an integer", std::runtime_error);
    CHECK_THROWS_WITH_AS(ParseDecisionsCsv("sequence,track_id,decision,label\na,1,keep,bad\n", "d.csv"),
                         doctest::Contains("d.csv:2: column 'label'"), std::runtime_error);
    CHECK_THROWS_WITH_AS(ParseDecisionsCsv("", "d.csv"), "d.csv: empty file (no header row)", std::runtime_error);
  }
}
