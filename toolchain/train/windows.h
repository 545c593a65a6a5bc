// Windows of beta consecutive steps cut from the runs of each track, and the train/val/test split.
//
// A window holds positions [beta][2] = (cx, cy) and box sizes [beta][2] = (w, h) in pixels: steps 0..alpha-1 are the past the
// forecaster sees, alpha..beta-1 the future it must predict. Windows start at run.first +
// k * stride (k = 0, 1, ...) while they fit inside the run; stride == beta gives the paper's
// non-overlapping windows.
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_WINDOWS_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_WINDOWS_H_

#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "formats/tracks_csv.h"
#include "toolchain/train/choices.h"

namespace trajcast::train {

struct Window {
  std::string sequence;
  int64_t track_id = 0;
  int64_t first_frame = 0;
  std::vector<float> xy;  // [beta][2]
  std::vector<float> wh;  // [beta][2], the box width and height (0 where the tracks carry none)
};

struct WindowCounts {
  size_t tracks = 0, runs = 0, windows = 0;  // runs: of at least beta frames
  size_t skipped_failed_tracks = 0;          // tracks with failed = 1 (not windowed)
};

// True when some observation of a window has a box size (w > 0 or h > 0): the tracks carry
// boxes, and --inputs xywh can use them.
bool WindowsCarryBoxes(const std::vector<Window>& windows);

// Cuts windows; tracks flagged failed are skipped. Throws std::runtime_error on alpha == 0,
// alpha >= beta or stride == 0.
std::vector<Window> CutWindows(const formats::TracksFile& file, uint32_t alpha, uint32_t beta,
                               uint32_t stride, WindowCounts* counts = nullptr);

enum class SplitMode { kSequence, kRandom };
// --split and run.json's "split".
inline constexpr std::pair<const char*, SplitMode> kSplitModeNames[] = {{"sequence", SplitMode::kSequence},
                                                                       {"random", SplitMode::kRandom}};

struct SplitOptions {
  SplitMode mode = SplitMode::kSequence;
  double test_fraction = 0.2;  // of all windows
  double val_fraction = 0.15;  // of the windows left for training
  uint64_t seed = 1;
  uint32_t alpha = 25;  // for the validation motion check (constant-velocity error of the future)
};

// Indices into the window list. kSequence: whole sequences go to test, then (of the rest) to
// validation, in a seeded random order, until each part holds about its fraction of the
// windows; no sequence is in two parts. kRandom: windows are shuffled and cut (the paper's
// protocol, which leaks neighbouring windows of one drive across the parts).
// Throws std::runtime_error when a part would be empty (too few windows or sequences).
struct Split {
  std::vector<size_t> train, val, test;
  std::vector<std::string> train_sequences, val_sequences, test_sequences;  // sorted, unique
  // kSequence and folds: validation windows' constant-velocity MSE over the training windows'
  // (of the 16 seeded draws of validation sequences, the one closest to 1 is kept); NaN for kRandom.
  double val_motion_ratio = NAN;
};
Split SplitWindows(const std::vector<Window>& windows, const SplitOptions& options);

// K-fold cross-validation by sequence: the sequences in a seeded random order, laid end to end by
// their window counts and cut into `folds` consecutive groups at the targets k/K of all windows
// (a sequence joins the group its midpoint falls in; no group is skipped or left empty). A
// different seed gives a different assignment, so repeats (--repeats) see different folds;
// a sequence larger than 1/K of the windows makes its group larger than the others.
// Throws when there are fewer than folds + 2 sequences.
std::vector<std::vector<std::string>> FoldSequences(const std::vector<Window>& windows, uint32_t folds,
                                                    uint64_t seed);
// Fold `fold`: its sequences are the test part; validation sequences come from the others (about
// val_fraction of their windows, the motion check above); the rest train.
Split FoldSplit(const std::vector<Window>& windows, const std::vector<std::vector<std::string>>& folds, uint32_t fold,
                const SplitOptions& options);
// Indices of the windows whose sequence is listed (in window order).
std::vector<size_t> WindowsOfSequences(const std::vector<Window>& windows, const std::vector<std::string>& sequences);

// Deterministic across platforms (std::shuffle is not): Fisher-Yates on a splitmix64 stream.
void SeededShuffle(std::vector<size_t>* v, uint64_t seed);
uint64_t SplitMix64(uint64_t* state);

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_WINDOWS_H_
