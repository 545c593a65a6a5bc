#include <doctest/doctest.h>

#include <stdexcept>
#include <string>

#include "formats/tracks_csv.h"

using trajcast::formats::FormatTracksCsv;
using trajcast::formats::ParseTracksCsv;
using trajcast::formats::SplitIntoRuns;

namespace {
std::string ErrorOf(const std::string& text) {
  try {
    ParseTracksCsv(text, "t.csv");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_SUITE("formats.tracks_csv") {
  TEST_CASE("rows are grouped into tracks sorted by frame, tracks sorted by sequence and id") {
    const auto f = ParseTracksCsv(
        "sequence,track_id,frame,cx,cy,w,h\n"
        "b,1,5,10,20,3,4\n"
        "a,2,7,1,2,3,4\n"
        "a,2,6,1.5,2.5,3,4\n"
        "b,1,4,9,19,3,4\n",
        "t.csv");
    REQUIRE(f.tracks.size() == 2);
    CHECK(f.tracks[0].sequence == "a");
    CHECK(f.tracks[0].observations[0].frame == 6);
    CHECK(f.tracks[0].observations[0].cx == doctest::Approx(1.5));
    CHECK(f.tracks[1].observations.size() == 2);
    CHECK_FALSE(f.has_score);
  }

  TEST_CASE("optional columns are read in any order and written back") {
    const std::string text =
        "sequence,track_id,frame,cx,cy,w,h,failed,class,score,kl_positive,kl_negative\n"
        "v,3,0,100,50,20,10,1,car,0.9,0.5,0.25\n"
        "v,3,1,101,50,20,10,1,car,0.8,0.5,0.25\n";
    const auto f = ParseTracksCsv(text, "t.csv");
    REQUIRE(f.tracks.size() == 1);
    CHECK(f.tracks[0].failed);
    CHECK(f.tracks[0].cls == "car");
    CHECK(f.tracks[0].kl_negative == doctest::Approx(0.25));
    CHECK(f.tracks[0].observations[1].score == doctest::Approx(0.8));
    const auto again = ParseTracksCsv(FormatTracksCsv(f), "again.csv");
    CHECK(again.tracks[0].observations[1].cx == doctest::Approx(101));
    CHECK(again.tracks[0].failed);
    CHECK(again.has_kl);
  }

  TEST_CASE("malformed input names the file, the line and the problem") {
    CHECK(ErrorOf("") == "t.csv: empty file (no header row)");
    CHECK(ErrorOf("sequence,track_id,frame,cx,cy,w\n").find("t.csv:1: header lacks the required column 'h'") == 0);
    CHECK(ErrorOf("sequence,track_id,frame,cx,cy,w,h,colour\n").find("t.csv:1: unknown column 'colour'") == 0);
    const std::string head = "sequence,track_id,frame,cx,cy,w,h\n";
    CHECK(ErrorOf(head + "a,1,0,1,2,3\n").find("t.csv:2: expected 7 fields, found 6") == 0);
    CHECK(ErrorOf(head + "a,1,x,1,2,3,4\n").find("t.csv:2: column 'frame': 'x' is not an integer") == 0);
    CHECK(ErrorOf(head + "a,1,0,1,nan,3,4\n").find("t.csv:2: column 'cy': 'nan' is not finite") == 0);
    CHECK(ErrorOf(head + "a,1,0,1,2,-3,4\n").find("t.csv:2: box size must not be negative") == 0);
    CHECK(ErrorOf(head + "a,1,0,1,2,3,4\na,1,0,1,2,3,4\n").find("has frame 0 twice") != std::string::npos);
    CHECK(ErrorOf("sequence,track_id,frame,cx,cy,w,h,failed\na,1,0,1,2,3,4,2\n").find("must be 0 or 1") !=
          std::string::npos);
  }

  TEST_CASE("blank lines, comments and CRLF line ends are accepted") {
    const auto f = ParseTracksCsv("# made by hand\r\nsequence,track_id,frame,cx,cy,w,h\r\n\r\na,1,0,1,2,3,4\r\n", "t.csv");
    CHECK(f.tracks.size() == 1);
  }

  TEST_CASE("runs are cut at gaps and short runs dropped") {
    std::string text = "sequence,track_id,frame,cx,cy,w,h\n";
    for (int fr : {0, 1, 2, 3, 5, 6, 10, 11, 12, 13, 14}) text += "a,1," + std::to_string(fr) + ",1,1,1,1\n";
    const auto f = ParseTracksCsv(text, "t.csv");
    const auto runs = SplitIntoRuns(f, 3);
    REQUIRE(runs.size() == 2);
    CHECK(runs[0].first == 0);
    CHECK(runs[0].length == 4);
    CHECK(runs[1].first == 6);
    CHECK(runs[1].length == 5);
  }
}
