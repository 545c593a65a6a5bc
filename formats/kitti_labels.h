// KITTI tracking labels (label_02/NNNN.txt) to tracks, for `trajcast import kitti` and firmware_sim's
// --kitti: one track per (sequence, track_id) of the
// selected classes, box centre in pixels. Format (../shared/data/README.md), one object per line,
// 17 space-separated columns:
//   frame track_id type truncated occluded alpha left top right bottom h w l x y z rotation_y
// DontCare rows (track_id -1) and unselected classes are skipped. Gaps in a track are kept as
// gaps in its frames; formats::SplitIntoRuns cuts them (the trainer and the runtime both do).
#ifndef TRAJCAST_FORMATS_KITTI_LABELS_H_
#define TRAJCAST_FORMATS_KITTI_LABELS_H_

#include <string>
#include <vector>

#include "formats/tracks_csv.h"

namespace trajcast::formats {

// Default vehicle classes, as in the data README.
std::vector<std::string> DefaultKittiClasses();

// Parses one label file's text; `sequence` names the tracks ("0001"), `name` is used in error
// messages ("NAME:LINE: problem"). classes are matched case-insensitively; the class column of
// the result is the lower-case KITTI type. Appends to `out` (its has_class is set).
void ParseKittiLabels(const std::string& text, const std::string& sequence, const std::string& name,
                      const std::vector<std::string>& classes, formats::TracksFile* out);

// Every NNNN.txt in dir, in name order; throws when dir has none or a file is malformed.
formats::TracksFile ImportKittiDirectory(const std::string& dir, const std::vector<std::string>& classes);

// path: one label file (its stem names the sequence) or a directory as ImportKittiDirectory.
formats::TracksFile ReadKittiLabels(const std::string& path,
                                    const std::vector<std::string>& classes = DefaultKittiClasses());

}  // namespace trajcast::formats

#endif  // TRAJCAST_FORMATS_KITTI_LABELS_H_
