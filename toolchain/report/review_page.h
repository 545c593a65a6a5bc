// The review page: one self-contained review.html (no external references; every strip embedded as
// a data URI) for the human step after `trajcast bootstrap`. A reviewer sees every track's strip
// with the automatic failure flag, sets keep/drop and failed/ok with buttons or keys, and saves
// decisions.csv in exactly the format `trajcast review` reads (formats/decisions_csv.h):
//   sequence,track_id,decision,label     decision keep|drop, label failed|ok or empty.
// Keys: k keep, d drop, f failed, o ok, 1 keep+ok+next, 2 drop+failed+next, 3 keep+failed+next,
// j/n/Down next, p/Up previous, u clear, s save. Progress is shown and kept in the browser's
// localStorage for that page, so a reviewer can close it and come back.
// For tests and scripts the page exposes window.trajcastReview.csv() (the file it would save).
#ifndef TRAJCAST_TOOLCHAIN_REPORT_REVIEW_PAGE_H_
#define TRAJCAST_TOOLCHAIN_REPORT_REVIEW_PAGE_H_

#include <cstddef>
#include <string>

namespace trajcast::report {

struct ReviewPageStats {
  size_t tracks = 0;        // tracks on the page (every track of the tracks CSV)
  size_t with_strip = 0;    // of which a strip PNG was found in the strips directory
  size_t flagged = 0;       // automatic failure flag set
  size_t bytes = 0;         // size of the page
};

// Reads tracks_csv (formats/tracks_csv.h) and the strips `<sequence>_w<k>_t<id>.jpg` (or .png) of strips_dir
// (as `trajcast bootstrap --review DIR` writes them); writes out_html atomically. A track without
// a strip is listed with "no strip". Throws std::runtime_error naming the file on bad input.
ReviewPageStats WriteReviewPage(const std::string& tracks_csv, const std::string& strips_dir,
                                const std::string& out_html);

}  // namespace trajcast::report

#endif  // TRAJCAST_TOOLCHAIN_REPORT_REVIEW_PAGE_H_
