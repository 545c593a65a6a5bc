// --folds K --repeats R: the summary over repeats, the per-sequence table and the per-horizon
// curves of report.json, and their printed tables (run_internal.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <ostream>
#include <set>

#include "toolchain/train/methods.h"
#include "toolchain/train/run_internal.h"
#include "toolchain/train/stats.h"

namespace trajcast::train::internal {
namespace {

// The references of the paired differences (summary_over_repeats.methods.<m>.paired_vs_<ref>).
constexpr const char* kPairedRefs[] = {"kalman", "linear_regression", "ridge_cv_residual"};

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / static_cast<double>(v.size());
}

// Sample standard deviation (n - 1); null for fewer than two values.
Json Sd(const std::vector<double>& v) {
  if (v.size() < 2) return nullptr;
  const double m = Mean(v);
  double ss = 0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / static_cast<double>(v.size() - 1));
}

Json IntervalJson(const Interval& i, bool defined) {
  return defined ? Json{{"mean", i.mean}, {"lo", i.lo}, {"hi", i.hi}} : Json{{"mean", i.mean}, {"lo", nullptr}, {"hi", nullptr}};
}

// The median over windows of ade[i] / ade_cv[i] (windows where constant velocity is exact skipped).
double MedianRatio(const std::vector<double>& ade, const std::vector<double>& cv) {
  std::vector<double> r;
  for (size_t i = 0; i < ade.size(); ++i) {
    if (cv[i] > 0) r.push_back(ade[i] / cv[i]);
  }
  if (r.empty()) return NAN;
  std::sort(r.begin(), r.end());
  const size_t n = r.size();
  return n % 2 ? r[n / 2] : (r[n / 2 - 1] + r[n / 2]) / 2;
}

std::set<std::string> AllMethods(const std::vector<CrossValRepeat>& reps) {
  std::set<std::string> names;
  for (const auto& r : reps) {
    for (const auto& [n, p] : *r.preds) names.insert(n);
  }
  return names;
}

}  // namespace

Json SummaryOverRepeats(const std::vector<CrossValRepeat>& reps, const Matrix& truth,
                        const std::vector<std::string>& cluster, const TrainSettings& s) {
  const ClusterBootstrap boot(cluster, s.bootstrap, s.split.seed);
  const bool defined = boot.clusters() >= 2;
  std::vector<std::map<std::string, WindowErrors>> errors(reps.size());
  for (size_t r = 0; r < reps.size(); ++r) {
    for (const auto& [name, p] : *reps[r].preds) errors[r][name] = PerWindowErrors(p, truth);
  }
  Json methods = Json::object();
  for (const auto& name : AllMethods(reps)) {
    std::vector<double> ratio, ade, median;
    Json paired = Json::object(), in = Json::array();
    for (const char* ref : kPairedRefs) {
      if (name != ref) paired[std::string("paired_vs_") + ref] = Json::array();
    }
    for (size_t r = 0; r < reps.size(); ++r) {
      if (!errors[r].count(name)) continue;
      const WindowErrors& e = errors[r].at(name);
      in.push_back(r + 1);
      ade.push_back(Mean(e.ade));
      if (errors[r].count("constant_velocity")) {
        const WindowErrors& cv = errors[r].at("constant_velocity");
        ratio.push_back(boot.Ratio(e.ade, cv.ade).mean);
        median.push_back(MedianRatio(e.ade, cv.ade));
      }
      for (const char* ref : kPairedRefs) {
        if (name == ref || !errors[r].count(ref)) continue;
        paired[std::string("paired_vs_") + ref].push_back(IntervalJson(boot.Difference(e.ade, errors[r].at(ref).ade), defined));
      }
    }
    Json m = {{"repeats", in.size()}, {"in_repeats", in},
              {"ade_mean", Mean(ade)}, {"ade_sd", Sd(ade)},
              {"ratio_to_cv", ratio}, {"ratio_to_cv_mean", ratio.empty() ? Json() : Json(Mean(ratio))},
              {"ratio_to_cv_sd", Sd(ratio)},
              {"median_window_ade_ratio", median.empty() ? Json() : Json(Mean(median))},
              {"median_window_ade_ratio_per_repeat", median}};
    m.update(paired);
    methods[name] = m;
  }
  return {{"repeats", reps.size()}, {"paper_repeats", PaperRepeats(s)},
          {"fold_rule", "per repeat r (0-based): the sequences in a random order of seed + r, cut at the cumulative "
                        "window targets k/K (a sequence goes to the fold its midpoint falls in)"},
          {"cnn_seeds", "seed + r * ensemble in repeat r (members: that seed + 0, 1, ...)"},
          {"ratio", "pooled out-of-fold ADE over constant velocity's, one value per repeat; sd over repeats (n - 1)"},
          {"paired", "ADE difference in px, method minus reference on the same windows, 95 % cluster bootstrap over "
                     "sequences, one {mean, lo, hi} per repeat the method has"},
          {"methods", methods}};
}

Json PerSequenceTable(const std::vector<CrossValRepeat>& reps, const Matrix& truth, const std::vector<std::string>& cluster) {
  std::vector<std::string> seqs;
  std::map<std::string, size_t> index;
  for (const auto& c : cluster) {
    if (index.emplace(c, seqs.size()).second) seqs.push_back(c);
  }
  std::vector<size_t> windows(seqs.size(), 0);
  for (const auto& c : cluster) ++windows[index[c]];
  Json methods = Json::object();
  for (const auto& name : AllMethods(reps)) {
    std::vector<double> sum(seqs.size(), 0.0);
    size_t n = 0;
    for (const auto& r : reps) {
      if (!r.preds->count(name)) continue;
      ++n;
      const WindowErrors e = PerWindowErrors(r.preds->at(name), truth);
      for (size_t i = 0; i < cluster.size(); ++i) sum[index[cluster[i]]] += e.ade[i];
    }
    std::vector<double> ade(seqs.size());
    for (size_t q = 0; q < seqs.size(); ++q) ade[q] = sum[q] / static_cast<double>(windows[q] * n);
    methods[name] = {{"ade", ade}, {"repeats", n}};
  }
  return {{"what", "ADE (px) of every method on each sequence's out-of-fold test windows, mean over the repeats "
                   "that have the method"},
          {"sequences", seqs}, {"windows", windows}, {"methods", methods}};
}

Json PerHorizonCurves(const std::vector<CrossValRepeat>& reps, const Matrix& truth) {
  const Eigen::Index steps = truth.cols() / 2;
  Json methods = Json::object();
  for (const auto& name : AllMethods(reps)) {
    std::vector<double> sum(static_cast<size_t>(steps), 0.0);
    size_t n = 0;
    for (const auto& r : reps) {
      if (!r.preds->count(name)) continue;
      ++n;
      const Matrix& p = r.preds->at(name);
      for (Eigen::Index w = 0; w < p.rows(); ++w) {
        for (Eigen::Index k = 0; k < steps; ++k) {
          const double dx = static_cast<double>(p(w, 2 * k)) - truth(w, 2 * k);
          const double dy = static_cast<double>(p(w, 2 * k + 1)) - truth(w, 2 * k + 1);
          sum[static_cast<size_t>(k)] += std::sqrt(dx * dx + dy * dy);
        }
      }
    }
    for (double& v : sum) v /= static_cast<double>(truth.rows()) * static_cast<double>(n);
    methods[name] = {{"ade", sum}, {"repeats", n}};
  }
  return {{"what", "mean displacement (px) at each future step 1..horizon, mean over windows and over the repeats "
                   "that have the method"},
          {"steps", steps}, {"methods", methods}};
}

namespace {

std::string Cell(const Json& iv) {
  char b[96];
  if (iv.at("lo").is_null()) {
    std::snprintf(b, sizeof b, "%+.2f", iv.at("mean").get<double>());
  } else {
    std::snprintf(b, sizeof b, "%+.2f [%+.2f, %+.2f]", iv.at("mean").get<double>(), iv.at("lo").get<double>(),
                  iv.at("hi").get<double>());
  }
  return b;
}

void PrintPaired(const Json& methods, std::ostream& out) {
  out << "\nPaired ADE differences of every CNN (px, method minus reference, 95 % cluster-bootstrap interval), "
         "one cell per repeat:\n";
  for (const auto& name : ReportOrder(MethodNames(Json{{"methods", methods}}))) {
    if (name.rfind("cnn_", 0) != 0) continue;
    const Json& m = methods.at(name);
    for (const char* ref : kPairedRefs) {
      const std::string key = std::string("paired_vs_") + ref;
      if (!m.contains(key) || m.at(key).empty()) continue;
      std::string line = name + " - " + ref + ":";
      int below = 0, above = 0;
      for (const auto& iv : m.at(key)) {
        line += "  " + Cell(iv);
        if (!iv.at("hi").is_null() && iv.at("hi").get<double>() < 0) ++below;
        if (!iv.at("lo").is_null() && iv.at("lo").get<double>() > 0) ++above;
      }
      out << line << "  (interval below 0 in " << below << ", above 0 in " << above << " of " << m.at(key).size()
          << ")\n";
    }
  }
}

}  // namespace

void PrintRepeatSummary(const Json& summary, const Json& per_sequence, std::ostream& out) {
  const Json& methods = summary.at("methods");
  const size_t repeats = summary.at("repeats").get<size_t>();
  const uint32_t paper = summary.at("paper_repeats").get<uint32_t>();
  out << "\nOver " << repeats << (repeats == 1 ? " repeat" : " repeats")
      << " (folds redrawn and CNN seeds seed + r x ensemble per repeat; "
      << (paper == 0 ? std::string("no paper's row") : "the paper's row in the first " + std::to_string(paper))
      << "): pooled ADE / constant velocity, mean ± sd (repeats); median per-window ADE ratio\n";
  char buf[256];
  for (const auto& name : ReportOrder(MethodNames(summary))) {
    const Json& m = methods.at(name);
    if (m.at("ratio_to_cv_mean").is_null()) continue;
    const std::string sd = m.at("ratio_to_cv_sd").is_null() ? "  --  " : [&] {
      char b[32];
      std::snprintf(b, sizeof b, "%.3f", m.at("ratio_to_cv_sd").get<double>());
      return std::string(b);
    }();
    std::snprintf(buf, sizeof buf, "%-26s %.3f ± %s (%zu)   median %.3f\n", name.c_str(),
                  m.at("ratio_to_cv_mean").get<double>(), sd.c_str(), m.at("repeats").get<size_t>(),
                  m.at("median_window_ade_ratio").is_null() ? NAN : m.at("median_window_ade_ratio").get<double>());
    out << buf;
  }
  PrintPaired(methods, out);
  // The per-sequence ADE of the physical baselines, the ridge and every CNN.
  const Json& pm = per_sequence.at("methods");
  std::vector<std::string> cols;
  for (const auto& n : ReportOrder(MethodNames(per_sequence))) {
    if (n == "constant_velocity" || n == "kalman" || n == "ridge_cv_residual" || n.rfind("cnn_", 0) == 0) cols.push_back(n);
  }
  out << "\nADE (px) per sequence, out of fold, mean over repeats:\n";
  std::snprintf(buf, sizeof buf, "%-10s %8s", "sequence", "windows");
  out << buf;
  for (const auto& c : cols) {
    std::snprintf(buf, sizeof buf, " %18.18s", c.c_str());
    out << buf;
  }
  out << "\n";
  const auto& seqs = per_sequence.at("sequences");
  for (size_t q = 0; q < seqs.size(); ++q) {
    std::snprintf(buf, sizeof buf, "%-10s %8zu", seqs[q].get<std::string>().c_str(),
                  per_sequence.at("windows")[q].get<size_t>());
    out << buf;
    for (const auto& c : cols) {
      std::snprintf(buf, sizeof buf, " %18.2f", pm.at(c).at("ade")[q].get<double>());
      out << buf;
    }
    out << "\n";
  }
}

}  // namespace trajcast::train::internal
