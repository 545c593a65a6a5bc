#include "toolchain/train/windows.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

namespace trajcast::train {

uint64_t SplitMix64(uint64_t* state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

void SeededShuffle(std::vector<size_t>* v, uint64_t seed) {
  uint64_t state = seed;
  for (size_t i = v->size(); i > 1; --i) {
    const size_t j = static_cast<size_t>(SplitMix64(&state) % i);
    std::swap((*v)[i - 1], (*v)[j]);
  }
}

std::vector<Window> CutWindows(const formats::TracksFile& file, uint32_t alpha, uint32_t beta,
                               uint32_t stride, WindowCounts* counts) {
  if (alpha == 0) throw std::runtime_error("alpha must be at least 1");
  if (alpha >= beta) {
    throw std::runtime_error("alpha (" + std::to_string(alpha) + ") must be less than beta (" +
                             std::to_string(beta) + ")");
  }
  if (stride == 0) throw std::runtime_error("stride must be at least 1");
  WindowCounts c;
  c.tracks = file.tracks.size();
  for (const auto& t : file.tracks) c.skipped_failed_tracks += t.failed ? 1 : 0;
  std::vector<Window> out;
  for (const formats::Run& run : formats::SplitIntoRuns(file, beta)) {
    const formats::Track& track = file.tracks[run.track_index];
    if (track.failed) continue;
    ++c.runs;
    for (size_t start = 0; start + beta <= run.length; start += stride) {
      Window w;
      w.sequence = track.sequence;
      w.track_id = track.track_id;
      w.first_frame = track.observations[run.first + start].frame;
      w.xy.resize(2 * static_cast<size_t>(beta));
      w.wh.resize(2 * static_cast<size_t>(beta));
      for (size_t t = 0; t < beta; ++t) {
        const auto& o = track.observations[run.first + start + t];
        w.xy[2 * t] = o.cx;
        w.xy[2 * t + 1] = o.cy;
        w.wh[2 * t] = o.w;
        w.wh[2 * t + 1] = o.h;
      }
      out.push_back(std::move(w));
    }
  }
  c.windows = out.size();
  if (counts) *counts = c;
  return out;
}

bool WindowsCarryBoxes(const std::vector<Window>& windows) {
  for (const Window& w : windows) {
    for (float v : w.wh) {
      if (v > 0) return true;
    }
  }
  return false;
}

namespace {

// Moves whole groups (in `order`) into `taken` until it holds about `target` windows: a group
// that would overshoot the target by more than a quarter is passed over, so one large sequence
// cannot swallow half the data; if none fits, the smallest is taken.
void TakeGroups(const std::vector<std::string>& order, const std::map<std::string, std::vector<size_t>>& groups,
                double target, std::set<std::string>* taken, size_t* taken_count) {
  for (const auto& name : order) {
    if (static_cast<double>(*taken_count) >= target) break;
    const double after = static_cast<double>(*taken_count + groups.at(name).size());
    if (after > 1.25 * target) continue;
    taken->insert(name);
    *taken_count += groups.at(name).size();
  }
  if (*taken_count == 0 && !order.empty()) {
    const std::string* smallest = &order.front();
    for (const auto& name : order) {
      if (groups.at(name).size() < groups.at(*smallest).size()) smallest = &name;
    }
    taken->insert(*smallest);
    *taken_count += groups.at(*smallest).size();
  }
}

// Constant-velocity MSE (last two past steps) of one window: how much it moves in a way the
// simplest forecaster misses.
double CvMse(const Window& w, uint32_t alpha) {
  const size_t beta = w.xy.size() / 2;
  if (alpha < 2 || alpha >= beta) return 0;
  double se = 0;
  for (int c = 0; c < 2; ++c) {
    const double p = w.xy[2 * (alpha - 1) + c], v = p - w.xy[2 * (alpha - 2) + c];
    for (size_t t = alpha; t < beta; ++t) {
      const double e = p + static_cast<double>(t - alpha + 1) * v - w.xy[2 * t + c];
      se += e * e;
    }
  }
  return se / static_cast<double>(2 * (beta - alpha));
}

double MeanCvMse(const std::vector<Window>& windows, const std::map<std::string, std::vector<size_t>>& groups,
                 const std::vector<std::string>& names, uint32_t alpha) {
  double s = 0;
  size_t n = 0;
  for (const auto& name : names) {
    for (size_t i : groups.at(name)) s += CvMse(windows[i], alpha), ++n;
  }
  return n ? s / static_cast<double>(n) : 0.0;
}

// Draws kValidationDraws seeded orders of `pool` (always leaving one sequence for training), takes
// about `target` windows of whole sequences from each, and keeps the draw whose validation windows
// move most like the training windows: |log(val CV MSE / train CV MSE)| smallest. A validation set
// of parked cars would otherwise select the network that predicts no motion.
std::set<std::string> ChooseValidation(const std::vector<Window>& windows,
                                       const std::map<std::string, std::vector<size_t>>& groups,
                                       const std::vector<std::string>& pool, const SplitOptions& options,
                                       double target, double* motion_ratio) {
  constexpr int kValidationDraws = 16;
  std::set<std::string> best;
  double best_score = INFINITY, best_ratio = NAN;
  for (int d = 0; d < kValidationDraws; ++d) {
    std::vector<size_t> perm(pool.size());
    for (size_t i = 0; i < perm.size(); ++i) perm[i] = i;
    uint64_t st = options.seed ^ (static_cast<uint64_t>(d) * 0x9E3779B97F4A7C15ull);
    SeededShuffle(&perm, d == 0 ? options.seed : SplitMix64(&st));
    std::vector<std::string> order;
    for (size_t i : perm) order.push_back(pool[i]);
    std::vector<std::string> candidates(order.begin(), order.end() - 1);
    std::set<std::string> val;
    size_t n_val = 0;
    TakeGroups(candidates, groups, target, &val, &n_val);
    std::vector<std::string> vs(val.begin(), val.end()), ts;
    for (const auto& n : pool) {
      if (!val.count(n)) ts.push_back(n);
    }
    const double v = MeanCvMse(windows, groups, vs, options.alpha), t = MeanCvMse(windows, groups, ts, options.alpha);
    const double ratio = t > 0 ? v / t : 1.0;
    const double score = ratio > 0 ? std::abs(std::log(ratio)) : INFINITY;
    if (score < best_score || best.empty()) {
      best_score = score;
      best_ratio = ratio;
      best = std::move(val);
    }
  }
  if (motion_ratio) *motion_ratio = best_ratio;
  return best;
}

}  // namespace

std::vector<std::vector<std::string>> FoldSequences(const std::vector<Window>& windows, uint32_t folds,
                                                    uint64_t seed) {
  std::map<std::string, size_t> count;
  for (const auto& w : windows) ++count[w.sequence];
  if (folds < 2) throw std::runtime_error("--folds must be at least 2");
  if (count.size() < static_cast<size_t>(folds) + 2) {
    const std::string fit = count.size() >= 4 ? "use --folds " + std::to_string(count.size() - 2) + " or fewer, " : "";
    throw std::runtime_error("--folds " + std::to_string(folds) + " needs windows from at least " +
                             std::to_string(folds + 2) + " sequences (test, validation and training in every fold), "
                             "these tracks have " + std::to_string(count.size()) + ": add clips, " + fit +
                             "or train without --folds");
  }
  std::vector<std::string> names;
  for (const auto& [n, c] : count) names.push_back(n);
  std::vector<size_t> perm(names.size());
  for (size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  SeededShuffle(&perm, seed ^ 0xF01D5ull);
  // The sequences in the seeded order, laid end to end by window count, cut at the targets
  // k/K of all windows: a sequence goes to the fold its midpoint falls in, never skipping a fold
  // (at most one fold further than the previous sequence's) and leaving none empty (late enough
  // that every remaining fold still gets a sequence).
  double total = 0;
  for (const auto& [n, c] : count) total += static_cast<double>(c);
  std::vector<std::vector<std::string>> out(folds);
  double before = 0;
  size_t prev = 0;
  for (size_t i = 0; i < perm.size(); ++i) {
    const double c = static_cast<double>(count[names[perm[i]]]);
    const double mid = (before + c / 2) / total;
    size_t f = std::min<size_t>(folds - 1, static_cast<size_t>(mid * folds));
    const size_t left = perm.size() - i;  // this sequence and those after it
    if (i == 0) f = 0;
    f = std::min(f, i == 0 ? size_t{0} : prev + 1);
    f = std::max(f, folds > left ? static_cast<size_t>(folds - left) : size_t{0});
    f = std::max(f, prev);
    out[f].push_back(names[perm[i]]);
    prev = f;
    before += c;
  }
  for (auto& f : out) std::sort(f.begin(), f.end());
  return out;
}

Split FoldSplit(const std::vector<Window>& windows, const std::vector<std::vector<std::string>>& folds, uint32_t fold,
                const SplitOptions& options) {
  if (fold >= folds.size()) throw std::runtime_error("fold out of range");
  std::map<std::string, std::vector<size_t>> groups;
  for (size_t i = 0; i < windows.size(); ++i) groups[windows[i].sequence].push_back(i);
  const std::set<std::string> test(folds[fold].begin(), folds[fold].end());
  std::vector<std::string> rest;
  size_t n_rest = 0;
  for (const auto& [name, members] : groups) {
    if (!test.count(name)) rest.push_back(name), n_rest += members.size();
  }
  if (rest.size() < 2) throw std::runtime_error("fold " + std::to_string(fold) + " leaves fewer than 2 sequences");
  SplitOptions o = options;
  o.seed = options.seed + 7919 * (fold + 1);
  Split s;
  const std::set<std::string> val =
      ChooseValidation(windows, groups, rest, o, options.val_fraction * static_cast<double>(n_rest), &s.val_motion_ratio);
  for (const auto& [name, members] : groups) {
    auto* part = test.count(name) ? &s.test : val.count(name) ? &s.val : &s.train;
    auto* names_of = test.count(name) ? &s.test_sequences : val.count(name) ? &s.val_sequences : &s.train_sequences;
    part->insert(part->end(), members.begin(), members.end());
    names_of->push_back(name);
  }
  std::sort(s.train.begin(), s.train.end());
  std::sort(s.val.begin(), s.val.end());
  std::sort(s.test.begin(), s.test.end());
  if (s.train.empty() || s.val.empty() || s.test.empty()) throw std::runtime_error("fold split left a part empty");
  return s;
}

std::vector<size_t> WindowsOfSequences(const std::vector<Window>& windows, const std::vector<std::string>& sequences) {
  const std::set<std::string> keep(sequences.begin(), sequences.end());
  std::vector<size_t> out;
  for (size_t i = 0; i < windows.size(); ++i) {
    if (keep.count(windows[i].sequence)) out.push_back(i);
  }
  return out;
}

Split SplitWindows(const std::vector<Window>& windows, const SplitOptions& options) {
  if (!(options.test_fraction > 0 && options.test_fraction < 1)) {
    throw std::runtime_error("--test-fraction must be in (0, 1)");
  }
  if (!(options.val_fraction > 0 && options.val_fraction < 1)) {
    throw std::runtime_error("--val-fraction must be in (0, 1)");
  }
  if (windows.size() < 3) {
    throw std::runtime_error("only " + std::to_string(windows.size()) +
                             " windows: need at least 3 for train, validation and test");
  }
  Split s;
  if (options.mode == SplitMode::kRandom) {
    std::vector<size_t> idx(windows.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    SeededShuffle(&idx, options.seed);
    const size_t n = idx.size();
    size_t n_test = static_cast<size_t>(std::lround(options.test_fraction * static_cast<double>(n)));
    n_test = std::clamp<size_t>(n_test, 1, n - 2);
    size_t n_val = static_cast<size_t>(std::lround(options.val_fraction * static_cast<double>(n - n_test)));
    n_val = std::clamp<size_t>(n_val, 1, n - n_test - 1);
    s.test.assign(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(n_test));
    s.val.assign(idx.begin() + static_cast<std::ptrdiff_t>(n_test),
                 idx.begin() + static_cast<std::ptrdiff_t>(n_test + n_val));
    s.train.assign(idx.begin() + static_cast<std::ptrdiff_t>(n_test + n_val), idx.end());
  } else {
    std::map<std::string, std::vector<size_t>> groups;
    for (size_t i = 0; i < windows.size(); ++i) groups[windows[i].sequence].push_back(i);
    if (groups.size() < 3) {
      const std::string beta = std::to_string(windows.front().xy.size() / 2);
      throw std::runtime_error("--split sequence needs windows from at least 3 sequences (test, validation, "
                               "training), these tracks have " + std::to_string(groups.size()) +
                               ": add clips (trajcast merge), or use --split random --stride " + beta +
                               " (= --beta; the paper's protocol, which leaks neighbouring windows of one drive "
                               "across the parts)");
    }
    std::vector<std::string> names;
    for (const auto& [name, members] : groups) names.push_back(name);
    std::vector<size_t> perm(names.size());
    for (size_t i = 0; i < perm.size(); ++i) perm[i] = i;
    SeededShuffle(&perm, options.seed);
    std::vector<std::string> order;
    for (size_t i : perm) order.push_back(names[i]);
    std::set<std::string> test, val;
    size_t n_test = 0;
    // Always leave two sequences for training and validation.
    std::vector<std::string> test_order(order.begin(), order.end() - 2);
    TakeGroups(test_order, groups, options.test_fraction * static_cast<double>(windows.size()), &test, &n_test);
    std::vector<std::string> rest;
    for (const auto& n : order) {
      if (!test.count(n)) rest.push_back(n);
    }
    val = ChooseValidation(windows, groups, rest, options, options.val_fraction * static_cast<double>(windows.size() - n_test),
                           &s.val_motion_ratio);
    for (const auto& [name, members] : groups) {
      auto* part = test.count(name) ? &s.test : val.count(name) ? &s.val : &s.train;
      auto* names_of = test.count(name) ? &s.test_sequences : val.count(name) ? &s.val_sequences : &s.train_sequences;
      part->insert(part->end(), members.begin(), members.end());
      names_of->push_back(name);
    }
  }
  if (options.mode == SplitMode::kRandom) {
    std::set<std::string> tr, va, te;
    for (size_t i : s.train) tr.insert(windows[i].sequence);
    for (size_t i : s.val) va.insert(windows[i].sequence);
    for (size_t i : s.test) te.insert(windows[i].sequence);
    s.train_sequences.assign(tr.begin(), tr.end());
    s.val_sequences.assign(va.begin(), va.end());
    s.test_sequences.assign(te.begin(), te.end());
  }
  std::sort(s.train.begin(), s.train.end());
  std::sort(s.val.begin(), s.val.end());
  std::sort(s.test.begin(), s.test.end());
  if (s.train.empty() || s.val.empty() || s.test.empty()) {
    throw std::runtime_error("split left a part empty (train " + std::to_string(s.train.size()) + ", val " +
                             std::to_string(s.val.size()) + ", test " + std::to_string(s.test.size()) + ")");
  }
  return s;
}

}  // namespace trajcast::train
