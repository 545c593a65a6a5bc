#include "toolchain/report/report.h"

#include "toolchain/report/report_internal.h"

namespace trajcast::report {

using namespace internal;

ReportSummary WriteReport(const ReportOptions& options) {
  ReportOptions o = options;
  if (o.out_html.empty()) throw std::runtime_error("--out is required");
  if (o.out_md.empty()) o.out_md = fs::path(o.out_html).replace_extension(".md").string();
  if (o.inputs.empty()) throw std::runtime_error("no run directory given");
  Builder b(o, Discover(o.inputs));
  const std::vector<Section> sections = b.Build();
  ReportSummary s = b.summary;
  const Inputs& in = b.inputs();
  s.train_runs = in.train.size();
  s.sims = in.sims.size();
  s.scores = in.scores.size();
  s.review_dirs = in.reviews.size();
  s.tracks_files = in.tracks.size();
  const std::string html = RenderHtml(o.title, sections);
  formats::WriteFileAtomically(o.out_html, html);
  if (!b.generated.empty()) formats::EnsureDirectory(b.generated.front().first.parent_path().string());
  for (const auto& [p, png] : b.generated) formats::WriteFileAtomically(p.string(), png);
  formats::WriteFileAtomically(o.out_md, RenderMd(o.title, sections));
  s.html_path = o.out_html;
  s.md_path = o.out_md;
  s.html_bytes = html.size();
  return s;
}

}  // namespace trajcast::report
