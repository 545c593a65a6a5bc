// `trajcast review`: applies a person's keep/drop decisions to a tracks CSV and, given human
// labels, scores the automatic tracking-failure test against them (toolchain/review/apply_decisions.h).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "formats/atomic_file.h"
#include "formats/decisions_csv.h"
#include "formats/tracks_csv.h"
#include "toolchain/cli/choice_option.h"
#include "toolchain/cli/commands.h"
#include "toolchain/report/review_page.h"
#include "toolchain/review/agreement.h"
#include "toolchain/review/apply_decisions.h"

namespace trajcast::cli {
namespace {

struct ReviewOptions {
  std::string tracks, decisions, out, json;
  review::UndecidedRule undecided = review::UndecidedRule::kKeep;
  std::string page, strips;  // --page review.html [--strips DIR]
};

std::string Value(const std::optional<double>& v) {
  if (!v) return "undefined";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", *v);
  return buf;
}

void RunReview(const ReviewOptions& o) {
  if (!o.page.empty()) {  // the review page for the person (toolchain/report/review_page.h)
    const std::string strips = o.strips.empty() ? std::filesystem::path(o.page).parent_path().string() : o.strips;
    const report::ReviewPageStats st = report::WriteReviewPage(o.tracks, strips.empty() ? "." : strips, o.page);
    std::printf("review: page with %zu tracks (%zu with a strip from %s, %zu flagged) -> %s\n", st.tracks, st.with_strip,
                strips.empty() ? "." : strips.c_str(), st.flagged, o.page.c_str());
    if (o.decisions.empty() && o.out.empty()) return;
  }
  if (o.decisions.empty()) throw CLI::RequiredError("--decisions");
  if (o.out.empty()) throw CLI::RequiredError("--out");
  const formats::TracksFile tracks = formats::ReadTracksCsv(o.tracks);
  const review::DecisionsFile decisions = formats::ReadDecisionsCsv(o.decisions);
  const review::UndecidedRule rule = o.undecided;
  const review::ApplyResult applied = review::ApplyDecisions(tracks, decisions, rule, o.decisions, o.tracks);
  std::optional<review::Agreement> agreement;
  const review::Confusion confusion = review::CompareWithLabels(tracks, decisions, o.tracks);
  if (confusion.total() > 0) agreement = review::ComputeAgreement(confusion);

  formats::WriteTracksCsv(o.out, applied.clean);
  if (!o.json.empty()) formats::WriteFileAtomically(o.json, review::SummaryJson(applied, rule, agreement));

  if (!applied.undecided.empty()) {
    std::string some;
    for (size_t i = 0; i < applied.undecided.size() && i < 5; ++i) {
      some += (i ? ", " : "") + applied.undecided[i].first + "/" + std::to_string(applied.undecided[i].second);
    }
    if (applied.undecided.size() > 5) some += ", ...";
    std::fprintf(stderr, "review: warning: %zu track(s) of %s have no decision in %s and are %s (--undecided %s): %s\n",
                 applied.undecided.size(), o.tracks.c_str(), o.decisions.c_str(),
                 rule == review::UndecidedRule::kKeep ? "kept" : "dropped",
                 review::UndecidedRuleName(rule), some.c_str());
  }
  std::printf("review: %zu tracks: %zu kept, %zu dropped; wrote %s\n", applied.kept + applied.dropped, applied.kept,
              applied.dropped, o.out.c_str());
  if (agreement) {
    const review::Confusion& c = agreement->confusion;
    std::printf("review: automatic failure test vs human labels (%lld labelled tracks, positive = failed)\n",
                static_cast<long long>(c.total()));
    std::printf("                 human failed   human ok\n");
    std::printf("  auto failed    TP %-10lld  FP %lld\n", static_cast<long long>(c.tp), static_cast<long long>(c.fp));
    std::printf("  auto ok        FN %-10lld  TN %lld\n", static_cast<long long>(c.fn), static_cast<long long>(c.tn));
    std::printf("  precision %s  recall %s  F1 %s  accuracy %s  Cohen's kappa %s\n", Value(agreement->precision).c_str(),
                Value(agreement->recall).c_str(), Value(agreement->f1).c_str(), Value(agreement->accuracy).c_str(),
                Value(agreement->kappa).c_str());
    if (c.mil_lost > 0) {
      std::printf("  %lld labelled track(s) the tracker lost (%lld labelled failed) are left out: flagged without a check\n",
                  static_cast<long long>(c.mil_lost), static_cast<long long>(c.mil_lost_human_failed));
    }
  } else if (decisions.has_label) {
    std::printf("review: the label column is empty: no agreement statistics\n");
  }
  if (!o.json.empty()) std::printf("review: wrote %s\n", o.json.c_str());
}

}  // namespace

void SetupReviewCommand(CLI::App& app) {
  auto o = std::make_shared<ReviewOptions>();
  CLI::App* cmd = app.add_subcommand(
      "review",
      "Apply keep/drop decisions (decisions.csv: sequence,track_id,decision[,label]; decision keep|drop, "
      "label failed|ok) and score the automatic failure flags against human labels");
  cmd->add_option("--tracks", o->tracks, "Tracks CSV (e.g. from trajcast bootstrap)")->required();
  cmd->add_option("--decisions", o->decisions, "decisions.csv: sequence,track_id,decision[,label] (required unless --page)");
  cmd->add_option("--out", o->out, "Clean tracks CSV (written atomically; required with --decisions)");
  cmd->add_option("--page", o->page, "Also (or only) write a self-contained review page: every track's strip, keep/drop "
                                     "and failed/ok buttons with keys, a button that saves decisions.csv");
  cmd->add_option("--strips", o->strips, "Folder of the bootstrap review strips for --page (default: the page's folder)");
  AddChoiceOption(cmd, "--undecided", &o->undecided, review::kUndecidedRuleNames, "rule",
                  "What happens to tracks without a decision (a warning counts them)", true);
  cmd->add_option("--json", o->json, "Also write the counts and agreement statistics as JSON");
  cmd->callback([o]() { RunReview(*o); });
}

}  // namespace trajcast::cli
