// trajcast_report: one self-contained HTML report (every image embedded as a data URI, no external
// reference of any kind) and a Markdown twin, from whatever the pipeline's stages wrote.
//
// Inputs are directories (searched recursively) or files. What is recognised, by content:
// - a training or eval run: report.json with "format": "trajcast-report" (run.json and the PNGs
//   beside it: fig3_trajectory, learning_*, fig4b_joint_blocks, fig5_independent, error_vs_horizon);
// - a firmware_sim report: JSON with latency_us and heap_allocations_after_init;
// - bootstrap scores against a synthetic scene's truth: *.scores.json with failure_test;
// - `trajcast review --json` statistics: JSON with kept, dropped and undecided_rule;
// - bootstrap review folders: <seq>_w<k>.jpg (window sheets) and <seq>_w<k>_t<id>.jpg (strips; .png accepted);
// - tracks CSVs (header sequence,track_id,frame,...), except a synthetic scene's truth/boxes;
// - synthetic scenes: scene.json; model files: *.tcm; inspect output: *inspect*.txt;
// - the demo's log of commands: commands.tsv (command, seconds, exit code, tab-separated).
// Optional fields (e.g. cross-validation results added to report.json later) are shown when
// present; a section whose inputs are missing says "not run", nothing is invented.
#ifndef TRAJCAST_TOOLCHAIN_REPORT_REPORT_H_
#define TRAJCAST_TOOLCHAIN_REPORT_REPORT_H_

#include <cstddef>
#include <string>
#include <vector>

namespace trajcast::report {

struct ReportOptions {
  std::vector<std::string> inputs;  // run directories or files
  std::string out_html;             // report.html
  std::string out_md;               // default: out_html with extension .md
  std::string title = "trajcast report";
  size_t max_strips = 6;            // review strips shown (flagged first)
  size_t max_sheets = 4;            // window contact sheets shown (Fig. 1)
  size_t max_fig2_tracks = 80;      // tracks drawn in Fig. 2
};

struct ReportSummary {
  size_t train_runs = 0, sims = 0, scores = 0, review_dirs = 0, tracks_files = 0, figures = 0;
  std::vector<std::string> not_run;  // sections shown as "not run"
  std::string html_path, md_path;
  size_t html_bytes = 0;
};

// Throws std::runtime_error naming the file on unreadable or malformed input it recognised.
ReportSummary WriteReport(const ReportOptions& options);

}  // namespace trajcast::report

#endif  // TRAJCAST_TOOLCHAIN_REPORT_REPORT_H_
