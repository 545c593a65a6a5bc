// The tracks CSV (formats/README.md): one row per observation of one vehicle.
//
//   sequence,track_id,frame,cx,cy,w,h[,score][,class][,failed][,kl_positive][,kl_negative][,lost]
//
// - sequence: the recording (video name, KITTI sequence "0001"); text without commas.
// - track_id: integer, unique within a sequence. frame: integer index in the source's frame rate.
// - cx, cy, w, h: box centre and size in pixels (finite, |v| <= 1e6; w, h >= 0).
// - score: detector confidence; class: e.g. "car"; failed: 0/1, the per-track tracking-failure
//   flag (same on every row of a track); kl_positive, kl_negative: the failure test's divergences;
//   lost: 0/1, the tracker (MIL) itself lost the target (then `failed` is 1 and no failure check
//   judged the track: agreement scoring leaves it out, toolchain/review/agreement.h).
// The header row is required; optional columns may be absent or in any order after the required
// ones. Rows of one track may come in any order; frames within a track must be unique.
#ifndef TRAJCAST_FORMATS_TRACKS_CSV_H_
#define TRAJCAST_FORMATS_TRACKS_CSV_H_

#include <cstdint>
#include <string>
#include <vector>

namespace trajcast::formats {

struct Observation {
  int64_t frame = 0;
  float cx = 0, cy = 0, w = 0, h = 0;
  float score = 1.0f;
};

struct Track {
  std::string sequence;
  int64_t track_id = 0;
  std::string cls;       // empty when the file has no class column
  bool failed = false;
  bool lost = false;      // false when the file has no lost column
  float kl_positive = 0;  // 0 when the file has no such column
  float kl_negative = 0;
  std::vector<Observation> observations;  // sorted by frame, unique frames
};

struct TracksFile {
  std::vector<Track> tracks;  // sorted by (sequence, track_id)
  bool has_score = false, has_class = false, has_failed = false, has_kl = false, has_lost = false;
};

// Parses a tracks CSV. Throws std::runtime_error "PATH:LINE: problem" on any malformed input
// (missing header column, unknown column, non-numeric, non-finite or beyond-float value, duplicate frame,
// inconsistent per-track fields). `name` is used in messages only.
TracksFile ParseTracksCsv(const std::string& text, const std::string& name);
TracksFile ReadTracksCsv(const std::string& path);

// Serialises; the optional columns are written when the corresponding has_* flag is set. Throws
// std::runtime_error for text the reader would not give back: a comma or line break in sequence
// or class, a sequence starting with '#' (the reader skips '#' lines as comments).
std::string FormatTracksCsv(const TracksFile& file);
void WriteTracksCsv(const std::string& path, const TracksFile& file);  // atomic

// A run: a maximal stretch of consecutive frames (no gap) of one track.
struct Run {
  size_t track_index = 0;   // into TracksFile::tracks
  size_t first = 0;         // index into the track's observations
  size_t length = 0;
};
// Cuts every track at its gaps; runs shorter than min_length are dropped.
std::vector<Run> SplitIntoRuns(const TracksFile& file, size_t min_length);

}  // namespace trajcast::formats

#endif  // TRAJCAST_FORMATS_TRACKS_CSV_H_
