// `trajcast report RUN_DIR... --out report.html`: one self-contained HTML report (images embedded)
// and report.md beside it, from whatever the pipeline's stages wrote (toolchain/report/report.h).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "toolchain/cli/commands.h"
#include "toolchain/report/report.h"

namespace trajcast::cli {

void SetupReportCommand(CLI::App& app) {
  auto o = std::make_shared<report::ReportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "One self-contained report.html (every image embedded) and report.md from run directories: training runs, "
      "bootstrap scores and review sheets, tracks CSVs, export/inspect output, firmware_sim reports");
  cmd->add_option("inputs", o->inputs, "Run directories (searched recursively) or files")->required();
  cmd->add_option("--out", o->out_html, "report.html (written atomically)")->required();
  cmd->add_option("--md", o->out_md, "Markdown twin (default: --out with extension .md; its generated figures go to "
                                     "<stem>_files/ beside it)");
  cmd->add_option("--title", o->title, "Title")->capture_default_str();
  cmd->add_option("--max-strips", o->max_strips, "Review strips shown in Fig. 1 (flagged first)")->capture_default_str();
  cmd->add_option("--max-sheets", o->max_sheets, "Window sheets shown in Fig. 1")->capture_default_str();
  cmd->add_option("--max-fig2-tracks", o->max_fig2_tracks, "Tracks drawn in Fig. 2")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->callback([o]() {
    const report::ReportSummary s = report::WriteReport(*o);
    std::printf("report: %zu training run(s), %zu firmware_sim report(s), %zu bootstrap score file(s), %zu review "
                "folder(s), %zu tracks file(s); %zu figures embedded\n",
                s.train_runs, s.sims, s.scores, s.review_dirs, s.tracks_files, s.figures);
    if (!s.not_run.empty()) {
      std::string l;
      for (const auto& n : s.not_run) l += (l.empty() ? "" : "; ") + n;
      std::printf("report: not run (no inputs): %s\n", l.c_str());
    }
    std::printf("report: wrote %s (%.1f MB) and %s\n", s.html_path.c_str(), double(s.html_bytes) / 1e6, s.md_path.c_str());
  });
}

}  // namespace trajcast::cli
