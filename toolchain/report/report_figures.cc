// The report's figures (Fig. 1-5, error against horizon), the failure test and the runtime.
#include "toolchain/report/report_internal.h"

#include <algorithm>
#include <array>
#include <map>
#include <set>

namespace trajcast::report::internal {

Section Builder::Fig1() {
  Section s{"fig1", "Fig. 1: tracked vehicles drawn on frames (bootstrap review sheets)", {}};
  if (in_.reviews.empty()) {
    NotRun(&s, "no bootstrap review folder (trajcast bootstrap --review DIR) among the inputs");
    return s;
  }
  size_t sheets = 0;
  std::vector<fs::path> flagged, ok;
  for (const auto& [d, r] : in_.reviews) {
    // One sheet per review folder first, then more while under the limit.
    if (!r.sheets.empty() && sheets < o_.max_sheets) {
      FileFigure(&s, r.sheets.front(), "Window sheet: 6 frames of one window, every tracked vehicle's box and id ('!' = flagged by the failure test)");
      ++sheets;
    }
    for (const auto& p : r.strips) ok.push_back(p);
  }
  for (const auto& [d, r] : in_.reviews) {
    for (size_t i = 1; i < r.sheets.size() && sheets < o_.max_sheets; ++i, ++sheets) {
      FileFigure(&s, r.sheets[i], "Window sheet");
    }
  }
  // Strips: flagged tracks first (the tracks CSVs say which), then others.
  std::set<std::pair<std::string, int64_t>> failed;
  for (const auto& t : in_.tracks) {
    for (const auto& tr : t.file.tracks) {
      if (tr.failed) failed.insert({tr.sequence, tr.track_id});
    }
  }
  static const std::regex strip_re(R"(^(.*)_w(\d+)_t(\d+)\.(jpg|png)$)");
  std::vector<fs::path> bad, good;
  for (const auto& p : ok) {
    std::smatch m;
    const std::string n = p.filename().string();
    if (std::regex_match(n, m, strip_re) && failed.count({m[1].str(), std::stoll(m[3].str())})) {
      bad.push_back(p);
    } else {
      good.push_back(p);
    }
  }
  size_t shown = 0;
  for (size_t i = 0; shown < o_.max_strips && (i < bad.size() || i < good.size()); ++i) {
    if (i < bad.size() && shown < o_.max_strips) {
      FileFigure(&s, bad[i], "Track strip, flagged as failed: crops at the first, middle and last frame, and the path on the first frame");
      ++shown;
    }
    if (i < good.size() && shown < o_.max_strips) {
      FileFigure(&s, good[i], "Track strip, not flagged");
      ++shown;
    }
  }
  size_t total = 0;
  for (const auto& [d, r] : in_.reviews) total += r.strips.size();
  s.Text(std::to_string(shown) + " of " + std::to_string(total) + " track strips shown; every strip is on the review page (review.html in each review folder).");
  return s;
}

Section Builder::Fig2() {
  Section s{"fig2", "Fig. 2: trajectories in the image", {}};
  std::vector<const TracksInfo*> sources;
  for (const auto& r : in_.train) {
    if (const TracksInfo* t = TracksOf(r); t && std::find(sources.begin(), sources.end(), t) == sources.end()) sources.push_back(t);
  }
  if (sources.empty() && !in_.tracks.empty()) sources.push_back(&in_.tracks.front());
  if (sources.empty()) {
    NotRun(&s, "no tracks CSV among the inputs");
    return s;
  }
  int n = 0;
  for (const TracksInfo* t : sources) {
    plot::Chart c;
    c.title = "Trajectories in the image: " + t->path.filename().string();
    c.x_label = "x (px)";
    c.y_label = "-y (px; image top is up)";
    size_t drawn = 0;
    const size_t step = std::max<size_t>(1, (t->file.tracks.size() + o_.max_fig2_tracks - 1) / o_.max_fig2_tracks);
    for (size_t i = 0; i < t->file.tracks.size(); i += step) {
      const auto& tr = t->file.tracks[i];
      plot::Series se;
      se.style = tr.failed ? plot::Style::kDashed : plot::Style::kLine;
      for (const auto& ob : tr.observations) {
        se.x.push_back(ob.cx);
        se.y.push_back(-ob.cy);
      }
      c.series.push_back(std::move(se));
      ++drawn;
    }
    plot::Series start{"track start", {}, {}, plot::Style::kPoints, plot::Color{0, 0, 0}};
    for (size_t i = 0; i < t->file.tracks.size(); i += step) {
      const auto& tr = t->file.tracks[i];
      if (tr.observations.empty()) continue;
      start.x.push_back(tr.observations.front().cx);
      start.y.push_back(-tr.observations.front().cy);
    }
    c.series.push_back(std::move(start));
    GenFigure(&s, "fig2_trajectories_" + std::to_string(n++) + ".png", Png(plot::RenderChart(c, 900, 560)),
              "Box-centre paths of " + std::to_string(drawn) + " of " + std::to_string(t->file.tracks.size()) +
                  " tracks of " + Rel(t->path, html_dir_) + " (dashed: flagged as failed; dots: where each track starts). "
                  "The paper drew sampled trajectories in 3-D (x, y, t); this is the image plane.");
  }
  return s;
}

Section Builder::Fig3() {
  Section s{"fig3", "Fig. 3: one test trajectory: past, truth and every method's forecast", {}};
  bool any = false;
  for (const auto& r : in_.train) {
    const fs::path p = r.dir / "fig3_trajectory.png";
    if (fs::exists(p)) {
      FileFigure(&s, p, "Run " + r.label + ": x and y against time of one test window: the observed past, the true future, and each method's forecast");
      any = true;
    }
  }
  if (!any) NotRun(&s, "no training run with fig3_trajectory.png among the inputs");
  return s;
}

plot::Chart BlocksChart(const Json& report) {
  const Json& m = report.value("methods", Json::object());
  plot::Chart c;
  c.title = "Test MSE per horizon block";
  c.x_label = "horizon block (index)";
  c.y_label = "MSE (px^2, log)";
  c.log_y = true;
  for (const auto& key : MethodsInPaperOrder(m)) {
    const Json* bm = At(m, {key.c_str(), "block_mse"});
    if (!bm || !bm->is_array()) continue;
    plot::Series se{key, {}, {}, plot::Style::kLinePoints};
    for (size_t i = 0; i < bm->size(); ++i) {
      se.x.push_back(double(i + 1));
      se.y.push_back((*bm)[i].is_number() ? (*bm)[i].get<double>() : NAN);
    }
    c.series.push_back(std::move(se));
  }
  if (At(report, {"blocks"}) && report["blocks"].size() == 5) {
    plot::Series se{"paper: independent", {}, {}, plot::Style::kDashed, plot::Color{0, 0, 0}};
    for (int i = 0; i < 5; ++i) {
      se.x.push_back(i + 1);
      se.y.push_back(kPaperBlocks[i]);
    }
    c.series.push_back(std::move(se));
  }
  return c;
}

plot::Chart HorizonChart(const Json& report, Table* steps) {
  const Json& m = report.value("methods", Json::object());
  plot::Chart c;
  c.title = "Test RMSE per future step";
  c.x_label = "future step (frames after the last observation)";
  c.y_label = "RMSE (px)";
  for (const auto& key : MethodsInPaperOrder(m)) {
    const Json* ps = At(m, {key.c_str(), "per_step_rmse"});
    if (!ps || !ps->is_array() || ps->empty()) continue;
    plot::Series se{key, {}, {}, plot::Style::kLine};
    for (size_t i = 0; i < ps->size(); ++i) {
      se.x.push_back(double(i + 1));
      se.y.push_back((*ps)[i].is_number() ? (*ps)[i].get<double>() : NAN);
    }
    c.series.push_back(std::move(se));
    std::vector<std::string> row{key};
    for (size_t k : {size_t(1), size_t(5), size_t(10), size_t(15), size_t(20), ps->size()}) {
      row.push_back(k <= ps->size() && (*ps)[k - 1].is_number() ? Fmt((*ps)[k - 1].get<double>(), 1) : "—");
    }
    steps->rows.push_back(row);
  }
  return c;
}

Section Builder::Fig45() {
  Section s{"fig45", "Fig. 4 and 5: learning curves and per-block errors", {}};
  bool any = false;
  for (const auto& r : in_.train) {
    const std::vector<std::pair<std::string, std::string>> files = {
        {"learning_curves.png", "Fig. 4a: validation MSE per epoch of every CNN strategy"},
        {"learning_joint.png", "Training and validation MSE of the joint CNN"},
        {"fig4b_joint_blocks.png", "Fig. 4b: the joint CNN's validation MSE per horizon block (its sub-tasks)"},
        {"learning_independent.png", "Training and validation MSE of the independent CNNs"},
        {"fig5_independent.png", "Fig. 5: learning curves of the independent CNN of each horizon block"},
        {"learning_iterative.png", "Training and validation MSE of the iterative (one-step) CNN"}};
    for (const auto& [f, cap] : files) {
      if (fs::exists(r.dir / f)) {
        FileFigure(&s, r.dir / f, "Run " + r.label + ". " + cap);
        any = true;
      }
    }
    // Per-block test MSE of every method, from report.json.
    const plot::Chart c = BlocksChart(r.report);
    if (!c.series.empty()) {
      GenFigure(&s, "blocks_" + SafeName(r) + ".png", Png(plot::RenderChart(c, 900, 520)),
                "Run " + r.label + ": test MSE per horizon block (" + Str(r.report, {"blocks"}) + ") of every method; dashed black: the paper's independent CNN");
      any = true;
    }
  }
  if (!any) NotRun(&s, "no training run among the inputs");
  return s;
}

std::string Builder::SafeName(const TrainRun& r) const {
  std::string n = Rel(r.dir, html_dir_);
  for (char& ch : n) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  return n;
}

Section Builder::Horizon() {
  Section s{"horizon", "Error against horizon", {}};
  bool any = false;
  for (const auto& r : in_.train) {
    Table t{{"method", "step 1", "step 5", "step 10", "step 15", "step 20", "step 25 (last)"}, {}};
    const plot::Chart c = HorizonChart(r.report, &t);
    if (c.series.empty()) continue;
    GenFigure(&s, "horizon_" + SafeName(r) + ".png", Png(plot::RenderChart(c, 900, 520)),
              "Run " + r.label + ": root mean squared error (over x and y) at each future step, every method");
    s.Add(std::move(t), "Run " + r.label + ", RMSE (px) at selected steps:");
    any = true;
  }
  if (!any) NotRun(&s, "no training run with per-step errors among the inputs");
  return s;
}

Section Builder::FailureTest() {
  Section s{"failure", "The failure test against truth (precision / recall)", {}};
  if (in_.scores.empty()) {
    NotRun(&s, "no bootstrap scores (trajcast bootstrap --truth) among the inputs");
  } else {
    s.Text("Positive = tracking failed. A track truly failed when it is unmatched, its vehicle leaves the frame, "
           "its end error exceeds half the truth box width, or its vehicle is on the opposite carriageway "
           "(toolchain/bootstrap/scoring.h). The paper reported 580 flagged against 553 found by a human, without "
           "precision or recall. The KL test is scored on the tracks it judged: a track MIL itself lost is flagged "
           "without any check and counted apart (MIL lost).");
    FailureScores(&s);
    FailureCombinations(&s);
  }
  FailureReview(&s);
  return s;
}

void Builder::FailureScores(Section* sec) {
  Section& s = *sec;
  // Per scene: the flags the bootstrap applied (its selected checks combined: "combined") and,
  // beside them, the paper's KL test alone ("failure_test").
  Table t{{"scores", "sequence", "tracks", "matched", "mean centre error px", "median track px", "MIL lost", "checks",
           "flags tp", "fp", "fn", "tn", "precision", "recall", "KL alone precision / recall", "fps"}, {}};
  Confusion all{}, kl{};
  for (const auto& sc : in_.scores) {
    const Json& f = sc.j.contains("combined") ? sc.j["combined"] : sc.j["failure_test"];
    const Json& k = sc.j["failure_test"];
    const Confusion fc = FlagCounts(sc.j, false), kc = FlagCounts(sc.j, true);
    for (int i = 0; i < 4; ++i) all[i] += fc[i], kl[i] += kc[i];
    t.rows.push_back({Rel(sc.path, html_dir_), Str(sc.j, {"sequence"}), Num(sc.j, {"tracks"}, 0), Num(sc.j, {"matched"}, 0),
                      Num(sc.j, {"mean_centre_error_px"}, 2), Num(sc.j, {"median_track_error_px"}, 2),
                      Num(sc.j, {"mil_lost", "tracks"}, 0, "not counted"), Str(sc.j, {"failure_checks"}, "kl"),
                      Num(f, {"tp"}, 0), Num(f, {"fp"}, 0), Num(f, {"fn"}, 0), Num(f, {"tn"}, 0),
                      Num(f, {"precision"}, 2, "undefined"), Num(f, {"recall"}, 2, "undefined"),
                      Num(k, {"precision"}, 2, "undefined") + " / " + Num(k, {"recall"}, 2, "undefined"),
                      Num(sc.j, {"fps"}, 1)});
  }
  t.rows.push_back({"all", "", "", "", "", "", "", "", Int(all[0]), Int(all[1]), Int(all[2]), Int(all[3]),
                    Precision(all), Recall(all), Precision(kl) + " / " + Recall(kl), ""});
  s.Add(std::move(t));
}

void Builder::FailureCombinations(Section* sec) {
  Section& s = *sec;
  // Each check and every combination, summed over the score files that ran it (scoring.h).
  std::vector<std::string> names;
  std::map<std::string, std::array<long long, 5>> sum;  // tp fp fn tn files
  std::set<std::string> selected;
  for (const auto& sc : in_.scores) {
    if (!sc.j.contains("combinations") || !sc.j["combinations"].is_object()) continue;
    if (sc.j.contains("failure_checks") && sc.j["failure_checks"].is_string()) {
      std::string sel = sc.j["failure_checks"].get<std::string>();
      for (char& ch : sel) ch = ch == ',' ? '+' : ch;
      selected.insert(sel);
    }
    for (const auto& [name, c] : sc.j["combinations"].items()) {
      if (!sum.count(name)) names.push_back(name);
      auto& a = sum[name];
      a[0] += c.value("tp", 0LL), a[1] += c.value("fp", 0LL), a[2] += c.value("fn", 0LL), a[3] += c.value("tn", 0LL);
      a[4] += 1;
    }
  }
  if (!names.empty()) {
    std::stable_sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
      return std::count(a.begin(), a.end(), '+') < std::count(b.begin(), b.end(), '+');
    });
    Table c{{"checks", "score files", "tp", "fp", "fn", "tn", "precision", "recall", "F1", "selected"}, {}};
    for (const std::string& n : names) {
      const auto& a = sum[n];
      const double p = a[0] + a[1] ? double(a[0]) / double(a[0] + a[1]) : -1;
      const double r = a[0] + a[2] ? double(a[0]) / double(a[0] + a[2]) : -1;
      c.rows.push_back({n, Int(a[4]), Int(a[0]), Int(a[1]), Int(a[2]), Int(a[3]), p < 0 ? "undefined" : Fmt(p, 2),
                        r < 0 ? "undefined" : Fmt(r, 2), p + r > 0 ? Fmt(2 * p * r / (p + r), 2) : "undefined",
                        selected.count(n) ? "yes" : ""});
    }
    s.Add(std::move(c), "Each failure check alone and every combination (a track flagged if any check of the "
                        "combination flags it), on the tracks MIL did not lose, summed over the scenes "
                        "(toolchain/bootstrap/failure_checks.h; selected = the run's --failure-checks):");
  }
}

void Builder::FailureReview(Section* sec) {
  Section& s = *sec;
  if (!in_.review_stats.empty()) {
    Table t{{"review", "tracks", "kept", "dropped", "labelled", "tracker lost", "tp", "fp", "fn", "tn", "precision", "recall",
             "kappa"}, {}};
    for (const auto& rs : in_.review_stats) {
      t.rows.push_back({Rel(rs.path, html_dir_), Num(rs.j, {"tracks"}, 0), Num(rs.j, {"kept"}, 0), Num(rs.j, {"dropped"}, 0),
                        Num(rs.j, {"labelled"}, 0), Num(rs.j, {"mil_lost", "labelled"}, 0, "not counted"),
                        Num(rs.j, {"confusion", "tp"}, 0), Num(rs.j, {"confusion", "fp"}, 0),
                        Num(rs.j, {"confusion", "fn"}, 0), Num(rs.j, {"confusion", "tn"}, 0),
                        Num(rs.j, {"precision"}, 2, "undefined"), Num(rs.j, {"recall"}, 2, "undefined"),
                        Num(rs.j, {"kappa"}, 2, "undefined")});
    }
    s.Add(std::move(t), "Against a person's labels (trajcast review --json):");
  } else {
    s.Text("Against a person's labels: not run (no trajcast review --json statistics among the inputs).");
  }
}

Section Builder::Runtime() {
  Section s{"runtime", "The runtime under firmware_sim: latency, deadline, degradation, work, arena", {}};
  if (in_.sims.empty()) {
    NotRun(&s, "no firmware_sim report among the inputs");
    return s;
  }
  Table t{{"quantity"}, {}};
  for (const auto& sim : in_.sims) t.head.push_back(Rel(sim.path, html_dir_));
  auto row = [&](const std::string& q, auto f) {
    std::vector<std::string> cells{q};
    for (const auto& sim : in_.sims) cells.push_back(f(sim.j));
    t.rows.push_back(cells);
  };
  auto ms = [](const Json& j, const char* k) {
    const auto v = Dbl(j, {"latency_us", k});
    return v ? Duration(*v) : std::string("—");
  };
  row("model", [&](const Json& j) { return fs::path(Str(j, {"inputs", "model"}, "")).filename().string() + " (" + Str(j, {"model", "strategy"}, "?") + ")"; });
  row("tracks", [&](const Json& j) { return fs::path(Str(j, {"inputs", "tracks"}, "")).filename().string(); });
  row("frames", [&](const Json& j) { return Num(j, {"frames"}, 0); });
  row("forecasts (network + degraded)", [&](const Json& j) { return Num(j, {"forecasts"}, 0); });
  row("degraded to constant velocity", [&](const Json& j) { return Num(j, {"degraded_forecasts"}, 0); });
  row("most vehicles at once", [&](const Json& j) { return Num(j, {"vehicles_max"}, 0); });
  row("deadline per frame", [&](const Json& j) { return Fmt(Dbl(j, {"deadline_us"}).value_or(NAN) / 1000, 2) + " ms"; });
  row("deadline misses", [&](const Json& j) { return Num(j, {"deadline_misses"}, 0); });
  row("latency median", [&](const Json& j) { return ms(j, "median"); });
  row("latency p99", [&](const Json& j) { return ms(j, "p99"); });
  row("latency p99.9", [&](const Json& j) { return ms(j, "p999"); });
  row("latency max", [&](const Json& j) { return ms(j, "max"); });
  row("work per forecast (multiply-adds)", [&](const Json& j) { return Num(j, {"work_per_forecast", "multiply_adds"}, 0); });
  row("kernel calls per forecast", [&](const Json& j) { return Num(j, {"work_per_forecast", "kernel_calls"}, 0); });
  row("work constant over the replay", [&](const Json& j) { return Str(j, {"work_per_forecast", "constant"}); });
  row("arena bytes", [&](const Json& j) { return Num(j, {"arena_bytes"}, 0); });
  row("heap allocations after Init", [&](const Json& j) { return Num(j, {"heap_allocations_after_init"}, 0) + (Str(j, {"heap", "counter_verified"}, "") == "true" ? " (counter verified)" : ""); });
  row("ADE / FDE, all forecasts (px)", [&](const Json& j) { return Num(j, {"ade"}, 2) + " / " + Num(j, {"fde"}, 2); });
  row("ADE / FDE, network only", [&](const Json& j) { return Num(j, {"accuracy", "network", "ade"}, 2) + " / " + Num(j, {"accuracy", "network", "fde"}, 2); });
  row("ADE / FDE, constant velocity on the same steps", [&](const Json& j) {
    return Num(j, {"accuracy", "constant_velocity_baseline", "ade"}, 2) + " / " + Num(j, {"accuracy", "constant_velocity_baseline", "fde"}, 2);
  });
  s.Add(std::move(t));
  for (const auto& sim : in_.sims) {
    const Json* e = At(sim.j, {"timing", "histogram", "bin_edges_us"});
    const Json* c = At(sim.j, {"timing", "histogram", "counts"});
    if (!e || !c || !e->is_array() || !c->is_array() || e->size() != c->size() + 1 || c->empty()) {
      s.Text("Latency histogram of " + Rel(sim.path, html_dir_) + ": not in the report.");
      continue;
    }
    plot::Histogram h;
    h.title = "Per-frame compute time";
    h.x_label = "latency (ms)";
    h.y_label = "frames (log)";
    h.log_y = true;
    for (const auto& x : *e) h.bin_edges.push_back(x.get<double>() / 1000);
    for (const auto& x : *c) h.counts.push_back(x.get<double>());
    for (const char* k : {"median", "p99"}) {
      if (auto v = Dbl(sim.j, {"latency_us", k})) h.vertical_markers.push_back(*v / 1000);
    }
    const double deadline = Dbl(sim.j, {"deadline_us"}).value_or(NAN) / 1000;
    const bool deadline_inside = std::isfinite(deadline) && deadline <= h.bin_edges.back() * 1.5;
    if (deadline_inside) h.vertical_markers.push_back(deadline);
    GenFigure(&s, "latency_" + std::to_string(&sim - in_.sims.data()) + ".png", Png(plot::RenderHistogram(h, 900, 480)),
              "Latency histogram of " + Rel(sim.path, html_dir_) + " (dashed: median, p99" +
                  (deadline_inside ? ", deadline " + Fmt(deadline, 1) + " ms" : "; the deadline, " + Fmt(deadline, 1) + " ms, is off the right end") + ")");
  }
  return s;
}

Section Builder::Export() {
  Section s{"export", "Export and inspect", {}};
  if (in_.inspect_texts.empty() && in_.models.empty()) {
    NotRun(&s, "no model file (.tcm) or inspect output among the inputs");
    return s;
  }
  for (const auto& p : in_.inspect_texts) {
    std::string t = ReadFileText(p.string());
    if (t.size() > 20000) t = t.substr(0, 20000) + "\n... (cut)";
    s.Text("Output of trajcast export / inspect (" + Rel(p, html_dir_) + "):");
    s.Pre(t);
  }
  if (in_.inspect_texts.empty()) s.Text("Model files found (sizes and hashes above); no inspect output (*inspect*.txt) among the inputs.");
  return s;
}

Section Builder::InputsList() {
  Section s{"inputs", "Inputs read", {}};
  std::string list;
  std::vector<std::string> u = in_.used;
  std::sort(u.begin(), u.end());
  u.erase(std::unique(u.begin(), u.end()), u.end());
  for (const auto& p : u) list += Rel(p, html_dir_) + "\n";
  s.Pre(list.empty() ? "(none)" : list);
  return s;
}


}  // namespace trajcast::report::internal
