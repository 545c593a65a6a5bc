#include "toolchain/report/report_internal.h"

namespace trajcast::report::internal {

std::vector<std::string> MethodsInPaperOrder(const Json& methods) {
  std::vector<std::string> names;
  if (methods.is_object()) {
    for (auto it = methods.begin(); it != methods.end(); ++it) names.push_back(it.key());
  }
  return train::PaperOrder(names);
}

std::string MethodLabel(const std::string& name) {
  const train::Method* m = train::FindMethod(name);
  if (m == nullptr) return name;
  if (m->paper_mse) return m->label;
  return std::string(m->label) + " (" + (m->paper_note ? m->paper_note : "not in the paper") + ")";
}

Json ReadJsonFile(const fs::path& p) {
  try {
    return Json::parse(ReadFileText(p.string()));
  } catch (const Json::exception& e) {
    throw std::runtime_error(p.string() + ": not valid JSON (" + e.what() + ")");
  }
}

bool Has(const Json& j, const char* k) { return j.is_object() && j.contains(k); }

namespace {

// A JSON input: a training run's report.json, a replay, bootstrap scores, review stats or a scene.
void ClassifyJson(const fs::path& p, Inputs* in) {
  std::error_code ec;
  if (fs::file_size(p, ec) > (64u << 20)) return;
  Json j;
  try {
    j = Json::parse(ReadFileText(p.string()));
  } catch (const Json::exception&) {
    return;  // not ours
  }
  if (!j.is_object()) return;
  const std::string name = p.filename().string();
  if (name == "report.json" && j.value("format", std::string()) == "trajcast-report") {
    TrainRun r;
    r.dir = p.parent_path();
    r.report = std::move(j);
    const fs::path run = r.dir / "run.json";
    r.run = fs::exists(run) ? ReadJsonFile(run) : Json::object();
    in->train.push_back(std::move(r));
  } else if (Has(j, "latency_us") && Has(j, "heap_allocations_after_init")) {
    in->sims.push_back({p, std::move(j)});
  } else if (Has(j, "failure_test") && Has(j, "mean_centre_error_px")) {
    in->scores.push_back({p, std::move(j)});
  } else if (Has(j, "kept") && Has(j, "dropped") && Has(j, "undecided_rule")) {
    in->review_stats.push_back({p, std::move(j)});
  } else if (name == "scene.json") {
    in->scenes.push_back({p, std::move(j)});
  } else {
    return;
  }
  in->used.push_back(p.string());
}

// An image: a review strip (SEQ_wK_tID) or a window sheet (SEQ_wK).
void ClassifyImage(const fs::path& p, Inputs* in) {
  static const std::regex strip_re(R"(^(.*)_w(\d+)_t(\d+)\.(jpg|png)$)"), sheet_re(R"(^(.*)_w(\d+)\.(jpg|png)$)");
  const std::string name = p.filename().string();
  std::smatch m;
  if (std::regex_match(name, m, strip_re)) {
    auto& d = in->reviews[p.parent_path()];
    d.dir = p.parent_path();
    d.strips.push_back(p);
  } else if (std::regex_match(name, m, sheet_re)) {
    auto& d = in->reviews[p.parent_path()];
    d.dir = p.parent_path();
    d.sheets.push_back(p);
  }
}

// A tracks CSV (bootstrap output, KITTI import, or merged), with its counts.
void ClassifyCsv(const fs::path& p, Inputs* in) {
  const std::string name = p.filename().string();
  if ((name == "truth.csv" || name == "boxes.csv") && fs::exists(p.parent_path() / "scene.json")) return;
  std::string head;
  {
    FILE* f = std::fopen(p.c_str(), "rb");
    if (!f) return;
    char buf[256];
    const size_t n = std::fread(buf, 1, sizeof buf, f);
    std::fclose(f);
    head.assign(buf, n);
  }
  if (head.rfind("sequence,track_id,frame", 0) != 0) return;
  TracksInfo t;
  t.path = p;
  const std::string text = ReadFileText(p.string());
  t.sha256 = Sha256Hex(text);
  t.file = formats::ParseTracksCsv(text, p.string());
  std::map<std::string, std::pair<int64_t, int64_t>> span;
  for (const auto& tr : t.file.tracks) {
    ++t.tracks;
    t.observations += tr.observations.size();
    t.flagged += tr.failed ? 1 : 0;
    if (tr.observations.size() >= 50) ++t.full;
    if (tr.observations.empty()) continue;
    auto it = span.find(tr.sequence);
    const int64_t a = tr.observations.front().frame, b = tr.observations.back().frame;
    if (it == span.end()) {
      span[tr.sequence] = {a, b};
    } else {
      it->second.first = std::min(it->second.first, a);
      it->second.second = std::max(it->second.second, b);
    }
  }
  t.sequences = span.size();
  for (const auto& [s, ab] : span) t.frames_spanned += ab.second - ab.first + 1;
  in->tracks.push_back(std::move(t));
  in->used.push_back(p.string());
}

}  // namespace

void Classify(const fs::path& p, Inputs* in, std::set<fs::path>* seen) {
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(p, ec);
  if (!seen->insert(ec ? p : canon).second) return;
  const std::string name = p.filename().string();
  const std::string ext = p.extension().string();
  if (ext == ".json") {
    ClassifyJson(p, in);
  } else if (ext == ".png" || ext == ".jpg") {
    ClassifyImage(p, in);
  } else if (ext == ".csv") {
    ClassifyCsv(p, in);
  } else if (ext == ".tcm") {
    in->models.push_back(p);
  } else if (ext == ".txt" && name.find("inspect") != std::string::npos) {
    in->inspect_texts.push_back(p);
    in->used.push_back(p.string());
  } else if (name == "commands.tsv") {
    in->command_logs.push_back(p);
    in->used.push_back(p.string());
  }
}

Inputs Discover(const std::vector<std::string>& paths) {
  Inputs in;
  std::set<fs::path> seen;
  for (const auto& a : paths) {
    const fs::path p(a);
    if (!fs::exists(p)) throw std::runtime_error(a + ": no such file or directory");
    if (fs::is_regular_file(p)) {
      Classify(p, &in, &seen);
      continue;
    }
    std::vector<fs::path> files;
    for (auto it = fs::recursive_directory_iterator(p, fs::directory_options::skip_permission_denied);
         it != fs::recursive_directory_iterator(); ++it) {
      const std::string n = it->path().filename().string();
      if (it->is_directory() && (n == "node_modules" || n == ".git" || (n.size() > 5 && n.substr(n.size() - 5) == ".ckpt"))) {
        it.disable_recursion_pending();
        continue;
      }
      if (it->is_regular_file()) files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) Classify(f, &in, &seen);
  }
  for (auto& [d, r] : in.reviews) {
    std::sort(r.sheets.begin(), r.sheets.end());
    std::sort(r.strips.begin(), r.strips.end());
  }
  std::sort(in.train.begin(), in.train.end(), [](const TrainRun& a, const TrainRun& b) { return a.dir < b.dir; });
  return in;
}

// ---------------------------------------------------------------- formatting
Confusion FlagCounts(const Json& score, bool kl_alone) {
  const Json& j = !kl_alone && score.contains("combined") ? score["combined"] : score["failure_test"];
  Confusion c{};
  int i = 0;
  for (const char* n : {"tp", "fp", "fn", "tn"}) c[i++] = j.value(n, 0LL);
  return c;
}
std::string Precision(const Confusion& c) { return c[0] + c[1] ? Fmt(double(c[0]) / double(c[0] + c[1]), 2) : "undefined"; }
std::string Recall(const Confusion& c) { return c[0] + c[2] ? Fmt(double(c[0]) / double(c[0] + c[2]), 2) : "undefined"; }

std::string Fmt(double v, int prec) {
  if (!std::isfinite(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}
// Microseconds as "12.3 µs" below a millisecond, "4.56 ms" above.
std::string Duration(double us) {
  if (!std::isfinite(us)) return "—";
  return us < 1000 ? Fmt(us, 1) + " \u00b5s" : Fmt(us / 1000, 2) + " ms";
}
std::string Int(long long v) {
  std::string s = std::to_string(v < 0 ? -v : v), out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i && (s.size() - i) % 3 == 0) out += ',';
    out += s[i];
  }
  return (v < 0 ? "-" : "") + out;
}
const Json* At(const Json& j, std::initializer_list<const char*> path) {
  const Json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return nullptr;
    p = &(*p)[k];
  }
  return p;
}
std::string Num(const Json& j, std::initializer_list<const char*> path, int prec, const char* missing) {
  const Json* v = At(j, path);
  if (!v || !v->is_number()) return missing;
  if (v->is_number_integer() || v->is_number_unsigned()) return Int(v->get<long long>());
  return Fmt(v->get<double>(), prec);
}
std::optional<double> Dbl(const Json& j, std::initializer_list<const char*> path) {
  const Json* v = At(j, path);
  if (!v || !v->is_number()) return std::nullopt;
  return v->get<double>();
}
std::string Str(const Json& j, std::initializer_list<const char*> path, const char* missing) {
  const Json* v = At(j, path);
  if (!v) return missing;
  if (v->is_string()) return v->get<std::string>();
  return v->dump();
}
// A JSON value as one short cell: scalars as they are, arrays/objects compacted.
std::string Cell(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    return Fmt(d, std::fabs(d) >= 100 ? 1 : std::fabs(d) >= 1 ? 3 : 5);
  }
  if (v.is_null()) return "null";
  std::string s = v.dump();
  if (s.size() > 160) s = s.substr(0, 157) + "...";
  return s;
}

std::string Rel(const fs::path& p, const fs::path& base) {
  std::error_code ec;
  const fs::path r = fs::relative(p, base, ec);
  return ec || r.empty() ? p.string() : r.string();
}

std::string Png(const plot::Image& img) {
  const std::vector<uint8_t> b = plot::EncodePng(img);
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

}  // namespace trajcast::report::internal
