// The report's text sections: what ran, data, Tables 1 and 2, cross-validation.
#include "toolchain/report/report_internal.h"

namespace trajcast::report::internal {

std::string Builder::RunLabel(const TrainRun& r) const {
  std::string l = Rel(r.dir, html_dir_);
  const std::string split = Str(r.report, {"settings", "split"}, "");
  const std::string tracks = fs::path(Str(r.report, {"tracks", "path"}, "")).filename().string();
  if (!tracks.empty() || !split.empty()) l += " (" + tracks + (split.empty() ? "" : ", " + split + " split") + ")";
  return l;
}

void Builder::NotRun(Section* s, const std::string& why) {
  s->NotRun(why);
  summary.not_run.push_back(s->title);
}

void Builder::FileFigure(Section* s, const fs::path& p, const std::string& caption) {
  Block b;
  b.kind = Block::Kind::kFigure;
  b.png = ReadFileText(p.string());
  b.text = caption + " [" + Rel(p, html_dir_) + "]";
  b.md_ref = Rel(p, md_dir_);
  s->blocks.push_back(std::move(b));
  in_.used.push_back(p.string());
  ++summary.figures;
}

void Builder::GenFigure(Section* s, const std::string& file, std::string png, const std::string& caption) {
  Block b;
  b.kind = Block::Kind::kFigure;
  b.text = caption + " (drawn by trajcast report)";
  b.md_ref = Rel(files_dir_ / file, md_dir_);
  generated.emplace_back(files_dir_ / file, png);
  b.png = std::move(png);
  s->blocks.push_back(std::move(b));
  ++summary.figures;
}

Section Builder::Glance() {
  Section s{"glance", "At a glance", {}};
  std::vector<std::string> lines;
  for (const auto& r : in_.train) {
    const Json& m = r.report.value("methods", Json::object());
    const std::string best = r.report.value("best_method", std::string());
    const Json* ranking = At(r.report, {"ranking"});
    const bool rankable = !ranking || ranking->value("rankable", true);
    std::string line = "Run " + r.label + ": " + Num(r.report, {"counts", "test"}, 0) + " test windows; " +
                       (rankable ? "best by MSE: " : "lowest MSE (too small to rank methods: " +
                                                         Str(*ranking, {"reason"}) + "): ") +
                       best + " (" + Num(m, {best.c_str(), "mse"}, 1) + " px^2, ADE " + Num(m, {best.c_str(), "ade"}, 1) + " px)";
    if (const Json* sum = At(r.report, {"crossval", "summary_over_repeats", "methods", "cnn_joint"})) {
      const Json& sm = *sum;
      if (sm.value("ratio_to_cv_mean", Json()).is_number()) {
        line += "; joint CNN ADE / constant velocity " + Fmt(sm.at("ratio_to_cv_mean").get<double>(), 3) +
                (sm.value("ratio_to_cv_sd", Json()).is_number() ? " ± " + Fmt(sm.at("ratio_to_cv_sd").get<double>(), 3) : "") +
                " over " + Num(sm, {"repeats"}, 0) + " repeat(s)";
      }
    }
    if (m.contains("cnn_joint")) line += "; joint CNN " + Num(m, {"cnn_joint", "mse"}, 1) + " px^2 (paper 3393.64)";
    if (m.contains("constant_velocity")) line += "; constant velocity " + Num(m, {"constant_velocity", "mse"}, 1);
    lines.push_back(line + ".");
  }
  // The flags the bootstrap applied (its selected checks combined, "combined" in the score file)
  // and, beside them, the paper's KL test alone ("failure_test").
  Confusion flags{}, kl{};
  std::set<std::string> checks;
  for (const auto& sc : in_.scores) {
    const Confusion fc = FlagCounts(sc.j, false), kc = FlagCounts(sc.j, true);
    for (int i = 0; i < 4; ++i) flags[i] += fc[i], kl[i] += kc[i];
    checks.insert(sc.j.contains("failure_checks") && sc.j["failure_checks"].is_string()
                      ? sc.j["failure_checks"].get<std::string>() : "kl");
  }
  auto pr = [](const Confusion& a) {
    return "tp " + Int(a[0]) + ", fp " + Int(a[1]) + ", fn " + Int(a[2]) + ", tn " + Int(a[3]) + "; precision " +
           Precision(a) + ", recall " + Recall(a);
  };
  if (!in_.scores.empty()) {
    std::string names;
    for (const auto& c : checks) names += (names.empty() ? "" : " / ") + c;
    lines.push_back("Failure flags against synthetic truth over " + std::to_string(in_.scores.size()) +
                    " scene(s), checks " + names + ": " + pr(flags) + " (the paper's KL test alone: " + pr(kl) + ").");
  }
  for (const auto& sim : in_.sims) {
    lines.push_back("Runtime replay " + Rel(sim.path, html_dir_) + ": " + Num(sim.j, {"frames"}, 0) + " frames, " +
                    Num(sim.j, {"forecasts"}, 0) + " forecasts (" + Num(sim.j, {"degraded_forecasts"}, 0) +
                    " degraded), latency median " + Duration(Dbl(sim.j, {"latency_us", "median"}).value_or(NAN)) +
                    ", p99 " + Duration(Dbl(sim.j, {"latency_us", "p99"}).value_or(NAN)) + ", " +
                    Num(sim.j, {"deadline_misses"}, 0) + " deadline misses, " +
                    Num(sim.j, {"heap_allocations_after_init"}, 0) + " heap allocations after Init.");
  }
  if (lines.empty()) NotRun(&s, "no training run, bootstrap score or runtime replay found in the inputs");
  for (auto& l : lines) s.Text(l);
  return s;
}

Section Builder::WhatRan() {
  Section s{"ran", "What ran: commands, settings, versions, data hashes", {}};
  for (const auto& p : in_.command_logs) {
    Table t{{"#", "command", "seconds", "exit"}, {}};
    std::istringstream lines(ReadFileText(p.string()));
    std::string line;
    int n = 0;
    while (std::getline(lines, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::vector<std::string> f;
      std::string cell;
      std::istringstream ls(line);
      while (std::getline(ls, cell, '\t')) f.push_back(cell);
      f.resize(3);
      t.rows.push_back({std::to_string(++n), f[0], f[1], f[2]});
    }
    s.Add(std::move(t), "Commands, in order (" + Rel(p, html_dir_) + "):");
  }
  if (in_.command_logs.empty()) s.Text("No command log (commands.tsv, written by scripts/demo) among the inputs.");
  Table v{{"artefact", "tool version", "created (UTC)", "data SHA-256"}, {}};
  for (const auto& r : in_.train) {
    v.rows.push_back({"training run " + r.label, Str(r.report, {"tool_version"}), Str(r.report, {"created_utc"}),
                      Str(r.report, {"tracks", "sha256"})});
  }
  for (const auto& t : in_.tracks) v.rows.push_back({"tracks " + Rel(t.path, html_dir_), "", "", t.sha256});
  for (const auto& m : in_.models) {
    v.rows.push_back({"model " + Rel(m, html_dir_) + " (" + Int(static_cast<long long>(fs::file_size(m))) + " bytes)", "", "",
                      Sha256Hex(ReadFileText(m.string()))});
  }
  for (const auto& sim : in_.sims) {
    v.rows.push_back({"firmware_sim " + Rel(sim.path, html_dir_), Str(sim.j, {"model", "tool_version"}, ""),
                      Str(sim.j, {"model", "created_utc"}, ""), ""});
  }
  v.rows.push_back({"this report", VersionLine("trajcast") + ", compiler " + __VERSION__, host::UtcNow(), ""});
  s.Add(std::move(v), "Versions and data hashes:");
  for (const auto& r : in_.train) {
    Table t{{"setting", "value"}, {}};
    const Json* st = At(r.report, {"settings"});
    if (st && st->is_object()) {
      for (auto it = st->begin(); it != st->end(); ++it) t.rows.push_back({it.key(), Cell(it.value())});
    }
    s.Add(std::move(t), "Training settings of " + r.label + ":");
  }
  if (!in_.scenes.empty()) {
    Table t{{"scene", "settings"}, {}};
    for (const auto& sc : in_.scenes) {
      std::string d;
      for (const char* k : {"seed", "frames", "fps", "width", "height", "vehicles"}) {
        const Json* x = At(sc.j, {k});
        if (x) d += std::string(d.empty() ? "" : ", ") + k + " " + Cell(x->is_array() ? Json(x->size()) : *x);
      }
      t.rows.push_back({Rel(sc.path.parent_path(), html_dir_), d});
    }
    s.Add(std::move(t), "Synthetic scenes (trajcast synth):");
  }
  return s;
}

Section Builder::DataTable() {
  Section s{"data", "Data (the paper's data counts beside ours)", {}};
  if (in_.tracks.empty() && in_.train.empty()) {
    NotRun(&s, "no tracks CSV or training run among the inputs");
    return s;
  }
  if (!in_.tracks.empty()) {
    Table t{{"tracks file", "sequences", "frames spanned", "tracks", ">= 50 steps", "observations", "flagged failed"}, {}};
    for (const auto& f : in_.tracks) {
      t.rows.push_back({Rel(f.path, html_dir_), Int(long(f.sequences)), Int(f.frames_spanned), Int(long(f.tracks)),
                        Int(long(f.full)), Int(long(f.observations)),
                        f.file.has_failed ? Int(long(f.flagged)) : std::string("no failed column")});
    }
    s.Add(std::move(t), "Tracks files (bootstrap output, KITTI import, or merged):");
  }
  Table t{{"quantity", "paper (Udacity, 20 fps)"}, {}};
  for (const auto& r : in_.train) t.head.push_back(r.label);
  auto row = [&](const std::string& q, const std::string& paper, auto f) {
    std::vector<std::string> cells{q, paper};
    for (const auto& r : in_.train) cells.push_back(f(r));
    t.rows.push_back(cells);
  };
  row("frames", "30,000", [&](const TrainRun& r) {
    const TracksInfo* ti = TracksOf(r);
    return ti ? Int(ti->frames_spanned) + " (spanned by tracks)" : std::string("—");
  });
  row("tracks (vehicles x windows)", "—", [&](const TrainRun& r) { return Num(r.report, {"counts", "tracks"}, 0); });
  row("gap-free runs", "—", [&](const TrainRun& r) { return Num(r.report, {"counts", "runs"}, 0); });
  row("50-step sequences (windows)", "1,281", [&](const TrainRun& r) { return Num(r.report, {"counts", "windows"}, 0); });
  row("train / validation / test", "1,024 / — / 257", [&](const TrainRun& r) {
    return Num(r.report, {"counts", "train"}, 0) + " / " + Num(r.report, {"counts", "val"}, 0) + " / " +
           Num(r.report, {"counts", "test"}, 0);
  });
  row("split", "random 80/20", [&](const TrainRun& r) { return Str(r.report, {"settings", "split"}); });
  row("flagged by the failure test", "580", [&](const TrainRun& r) {
    const TracksInfo* ti = TracksOf(r);
    return ti && ti->file.has_failed ? Int(long(ti->flagged)) + " of " + Int(long(ti->tracks)) + " tracks" : std::string("—");
  });
  row("failures found by a human", "553", [&](const TrainRun&) {
    long long n = 0;
    bool any = false;
    for (const auto& rs : in_.review_stats) {
      const Json* c = At(rs.j, {"confusion"});
      if (c) {
        any = true;
        n += c->value("tp", 0LL) + c->value("fn", 0LL);
      }
    }
    return any ? Int(n) + " (trajcast review labels)" : std::string("not run (no review labels)");
  });
  row("failed tracks skipped by train", "0 (kept all)", [&](const TrainRun& r) { return Num(r.report, {"counts", "skipped_failed_tracks"}, 0); });
  if (!in_.train.empty()) s.Add(std::move(t), "The paper's data beside each training run's:");
  return s;
}

const TracksInfo* Builder::TracksOf(const TrainRun& r) const {
  const std::string sha = Str(r.report, {"tracks", "sha256"}, "");
  for (const auto& t : in_.tracks) {
    if (t.sha256 == sha) return &t;
  }
  return nullptr;
}

Section Builder::Table1() {
  Section s{"table1", "Table 1: test MSE per horizon block (px^2)", {}};
  if (in_.train.empty()) {
    NotRun(&s, "no training run (report.json) among the inputs");
    return s;
  }
  for (const auto& r : in_.train) {
    const Json& m = r.report.value("methods", Json::object());
    std::vector<std::string> blocks;
    if (const Json* b = At(r.report, {"blocks"}); b && b->is_array()) {
      for (const auto& x : *b) blocks.push_back(Cell(x));
    }
    Table t{{"method"}, {}};
    for (const auto& b : blocks) t.head.push_back(b);
    const bool paper_blocks = blocks.size() == 5;
    if (paper_blocks) {
      std::vector<std::string> row{"paper: independent CNN"};
      for (const char* v : kPaperBlockText) row.push_back(v);
      t.rows.push_back(row);
    }
    for (const auto& key : MethodsInPaperOrder(m)) {
      std::vector<std::string> row{key};
      if (const Json* bm = At(m, {key.c_str(), "block_mse"}); bm && bm->is_array()) {
        for (const auto& x : *bm) row.push_back(x.is_number() ? Fmt(x.get<double>(), 1) : "—");
      }
      row.resize(t.head.size(), "—");
      t.rows.push_back(row);
    }
    s.Add(std::move(t), "Run " + r.label + " (" + Num(r.report, {"counts", "test"}, 0) + " test windows)" +
                            (paper_blocks ? "; first row: the paper's independent CNN (its Table 1)." : "; block layout differs from the paper's 5 blocks."));
  }
  return s;
}

namespace {

// Every method of any run, and every row of the paper's Table 2, in the paper's order.
std::vector<std::string> Table2Methods(const std::vector<TrainRun>& runs) {
  Json all = Json::object();
  for (const train::Method& m : train::Methods()) {
    if (m.paper_mse) all[m.name] = true;
  }
  for (const auto& r : runs) {
    for (const auto& key : MethodsInPaperOrder(r.report.value("methods", Json::object()))) all[key] = true;
  }
  return MethodsInPaperOrder(all);
}

}  // namespace

void Builder::Table2Row(const std::string& key, Table* t) const {
  const train::Method* method = train::FindMethod(key);
  std::vector<std::string> row{MethodLabel(key), method && method->paper_mse ? method->paper_mse : "—"};
  for (const auto& r : in_.train) {
    const Json& m = r.report.value("methods", Json::object());
    if (!m.contains(key)) {
      row.push_back("not run");
      row.push_back("");
      continue;
    }
    std::string mse = Num(m, {key.c_str(), "mse"}, 1);
    if (r.report.value("best_method", std::string()) == key) mse += " (best)";
    row.push_back(mse);
    row.push_back(Num(m, {key.c_str(), "ade"}, 1) + " / " + Num(m, {key.c_str(), "fde"}, 1));
  }
  t->rows.push_back(row);
}

// The row of what the paper printed for its independent CNN: the sum of its block MSEs.
void Builder::Table2IndependentSum(Table* t) const {
  const std::string key = train::CnnMethod(Strategy::kIndependent).name;
  std::vector<std::string> row{"Independent CNN, sum of its 5 blocks (what the paper printed)", kPaperIndependentSum};
  for (const auto& r : in_.train) {
    const Json& m = r.report.value("methods", Json::object());
    row.push_back(m.contains(key) ? Num(m, {key.c_str(), "block_mse_sum"}, 1) : "not run");
    row.push_back("");
  }
  t->rows.push_back(row);
}

Section Builder::Table2() {
  Section s{"table2", "Table 2: test MSE of every method (px^2), the paper's beside ours", {}};
  if (in_.train.empty()) {
    NotRun(&s, "no training run (report.json) among the inputs");
    return s;
  }
  s.Text("MSE in px^2 is the mean over x, y and all future steps; ADE/FDE in px. Note: the paper's "
         "'Independent CNN 15,181.6' is the SUM of its five block MSEs (558.3 + 1,574.4 + 2,684.4 + 4,172.1 + 6,192.5); "
         "their mean, comparable to every other row, is 3,036.31, which would beat its joint CNN (3,393.64). "
         "Both are shown. The paper's baseline order (mean beating last value and linear regression) is implausible "
         "for moving vehicles; our numbers are what the data gives, not tuned towards the paper's.");
  for (const auto& r : in_.train) {
    if (const Json* rk = At(r.report, {"ranking"}); rk && !rk->value("rankable", true)) {
      s.Text("Run " + r.label + ": too small to rank methods (" + Str(*rk, {"reason"}) + "); its column reports means, "
             "not a ranking.");
    }
  }
  Table t{{"method", "paper MSE"}, {}};
  for (const auto& r : in_.train) {
    t.head.push_back(r.label + ": MSE");
    t.head.push_back("ADE / FDE");
  }
  for (const auto& key : Table2Methods(in_.train)) {
    Table2Row(key, &t);
    if (key == train::CnnMethod(Strategy::kIndependent).name) Table2IndependentSum(&t);
  }
  s.Add(std::move(t));
  // Training cost of the CNNs.
  Table c{{"run", "method", "epochs", "training seconds", "parameters per network"}, {}};
  for (const auto& r : in_.train) {
    for (const auto& name : MethodsInPaperOrder(r.report.value("methods", Json::object()))) {
      const char* k = name.c_str();
      if (!At(r.report, {"methods", k, "training"})) continue;
      c.rows.push_back({r.label, k, Num(r.report, {"methods", k, "training", "epochs_done"}, 0),
                        Num(r.report, {"methods", k, "training", "seconds_total"}, 1),
                        Num(r.report, {"methods", k, "training", "parameters_per_network"}, 0)});
    }
  }
  if (!c.rows.empty()) s.Add(std::move(c), "CNN training (early stopping on validation; the paper trained 10,000 epochs, 28-48 h on a GTX 1080 Ti):");
  return s;
}

Section Builder::CrossValidation() {
  Section s{"cv", "Cross-validation and intervals (when the run has them)", {}};
  // report.json "crossval" (train --folds: the pooled out-of-fold windows) or "intervals" (train,
  // eval: the test windows), both written by toolchain/train/crossval.cc IntervalTable.
  auto cell = [](const Json* iv, int prec) -> std::string {
    if (!iv || !iv->contains("mean")) return "—";
    std::string c = Fmt(iv->at("mean").get<double>(), prec);
    if (iv->contains("lo") && iv->at("lo").is_number() && iv->at("hi").is_number()) {
      c += " [" + Fmt(iv->at("lo").get<double>(), prec) + ", " + Fmt(iv->at("hi").get<double>(), prec) + "]";
    }
    return c;
  };
  bool any = false;
  for (const auto& r : in_.train) {
    for (const char* key : {"crossval", "intervals"}) {
      const Json* table = At(r.report, {key});
      if (!table || !table->contains("methods")) continue;
      any = true;
      const Json& methods = table->at("methods");
      Table t{{"method", "MSE px^2", "ADE px", "FDE px", "ADE - Kalman px", "ADE / constant velocity", "against Kalman"}, {}};
      for (const auto& name : MethodsInPaperOrder(methods)) {
        const Json& m = methods.at(name);
        const Json* d = At(m, {"minus_kalman", "ade"});
        std::string verdict = name == "kalman" ? "(reference)" : "interval includes 0";
        if (d && d->value("hi", Json()).is_number() && d->at("hi").get<double>() < 0) verdict = "better";
        if (d && d->value("lo", Json()).is_number() && d->at("lo").get<double>() > 0) verdict = "worse";
        if (d && !d->value("lo", Json()).is_number()) verdict = "no interval";
        t.rows.push_back({name, cell(At(m, {"mse"}), 1), cell(At(m, {"ade"}), 2), cell(At(m, {"fde"}), 1),
                          d ? cell(d, 2) : "—", cell(At(m, {"ade_over_constant_velocity"}), 3), verdict});
      }
      const std::string what = std::string(key) == "crossval"
                                   ? "cross-validation by sequence, " + Num(r.report, {"settings", "folds"}, 0) +
                                         " folds, every window scored once out of fold"
                                   : "test windows";
      s.Add(std::move(t), "Run " + r.label + ", " + what + ": " + Num(*table, {"windows"}, 0) + " windows from " +
                              Num(*table, {"sequences"}, 0) + " sequence(s); mean [" + Str(*table, {"interval"}) +
                              ", " + Num(*table, {"resamples"}, 0) + " resamples]. 'better'/'worse': the paired "
                              "95 % interval of the ADE difference to the Kalman filter excludes 0." +
                              (At(*table, {"repeats"}) ? " This table is repeat 1's; the summary over repeats follows." : ""));
      if (const Json* rk = At(*table, {"ranking"}); rk && !rk->value("rankable", true)) {
        s.Text("Too small to rank methods: " + Str(*rk, {"reason"}) + ".");
      }
      if (const Json* sum = At(*table, {"summary_over_repeats"})) RepeatSummary(&s, r, *sum);
      if (const Json* rl = At(*table, {"ridge_lambda"})) {
        s.Text("Ridge on the CV residual: its penalty chosen by " + Cell(rl->value("methods", Json::array())) + " in " +
               Num(*rl, {"fits"}, 0) + " fits; the grid was extended in " + Num(*rl, {"grid_extended"}, 0) +
               " and the choice is still at the grid's edge (a bound, not a choice) in " + Num(*rl, {"at_grid_edge"}, 0) + ".");
      }
    }
  }
  if (!any) NotRun(&s, "no run among the inputs has interval tables (trajcast train writes them in report.json)");
  return s;
}

void Builder::RepeatSummary(Section* s, const TrainRun& r, const Json& sum) {
  auto iv = [](const Json& i) {
    std::string c = i.value("mean", Json()).is_number() ? Fmt(i.at("mean").get<double>(), 2) : "—";
    if (i.value("lo", Json()).is_number() && i.value("hi", Json()).is_number()) {
      c += " [" + Fmt(i.at("lo").get<double>(), 2) + ", " + Fmt(i.at("hi").get<double>(), 2) + "]";
    }
    return c;
  };
  auto list = [&](const Json& m, const char* key) {
    if (!m.contains(key) || !m.at(key).is_array() || m.at(key).empty()) return std::string("—");
    std::string c;
    for (const auto& i : m.at(key)) c += (c.empty() ? "" : "; ") + iv(i);
    return c;
  };
  Table t{{"method", "repeats", "ADE / CV mean", "sd", "median window ratio", "ADE - Kalman px per repeat",
           "ADE - linear regression px per repeat", "ADE - ridge px per repeat"}, {}};
  const Json& methods = sum.value("methods", Json::object());
  for (const auto& name : MethodsInPaperOrder(methods)) {
    const Json& m = methods.at(name);
    t.rows.push_back({name, Num(m, {"repeats"}, 0), Num(m, {"ratio_to_cv_mean"}, 3), Num(m, {"ratio_to_cv_sd"}, 3),
                      Num(m, {"median_window_ade_ratio"}, 3), list(m, "paired_vs_kalman"),
                      list(m, "paired_vs_linear_regression"), list(m, "paired_vs_ridge_cv_residual")});
  }
  const std::string paper_repeats = Num(sum, {"paper_repeats"}, 0);
  const std::string paper = paper_repeats == "0" || paper_repeats == "—" ? "no paper's row"
                                                                         : "the paper's row in the first " + paper_repeats;
  s->Add(std::move(t), "Run " + r.label + ", summary over " + Num(sum, {"repeats"}, 0) +
                           " repeat(s) of the cross-validation (folds redrawn, CNN seeds seed + r x ensemble; " + paper +
                           "): the pooled ADE over constant velocity's, mean and sd over repeats; paired ADE "
                           "differences, one 95 % cluster-bootstrap interval per repeat.");
  const Json* ps = At(r.report, {"per_sequence"});
  if (ps && ps->contains("sequences") && ps->contains("methods")) {
    Table q{{"sequence", "windows"}, {}};
    std::vector<std::string> cols;
    for (const auto& name : MethodsInPaperOrder(ps->at("methods"))) {
      if (name == "constant_velocity" || name == "kalman" || name == "ridge_cv_residual" || name.rfind("cnn_", 0) == 0) {
        cols.push_back(name);
        q.head.push_back(name + " ADE px");
      }
    }
    for (size_t i = 0; i < ps->at("sequences").size(); ++i) {
      std::vector<std::string> row{Cell(ps->at("sequences")[i]), Cell(ps->at("windows")[i])};
      for (const auto& c : cols) row.push_back(Fmt(ps->at("methods").at(c).at("ade")[i].get<double>(), 2));
      q.rows.push_back(row);
    }
    s->Add(std::move(q), "Run " + r.label + ", ADE per sequence (out of fold, mean over repeats):");
  }
  const fs::path dir = r.dir;
  for (const char* png : {"ade_vs_horizon.png", "ade_per_sequence.png"}) {
    if (fs::exists(dir / png)) FileFigure(s, dir / png, "Run " + r.label + ": " + png);
  }
}

}  // namespace trajcast::report::internal
