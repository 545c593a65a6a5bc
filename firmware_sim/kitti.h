// KITTI tracking labels (label_02/NNNN.txt) read directly into tracks, so the simulator can replay
// them without an import step. One object per line, 17 space-separated columns:
//   frame track_id type truncated occluded alpha left top right bottom h w l x y z rotation_y
// Kept: Car, Van and Truck (class "car", "van", "truck"); everything else (DontCare, pedestrians,
// ...) is skipped. The observation is the box centre ((left+right)/2, (top+bottom)/2) and size.
// The sequence is the file name without extension ("0001"). KITTI runs at 10 fps.
#ifndef TRAJCAST_FIRMWARE_SIM_KITTI_H_
#define TRAJCAST_FIRMWARE_SIM_KITTI_H_

#include <string>

#include "formats/tracks_csv.h"

namespace trajcast::firmware_sim {

// path: one label file, or a directory whose *.txt files are read in name order.
// Throws std::runtime_error "PATH:LINE: problem" on a malformed line (column count, a number
// that does not parse or is not finite, a box with right < left or bottom < top, a frame seen
// twice for one track), or naming the path when it cannot be read or holds no label file.
formats::TracksFile ReadKittiLabels(const std::string& path);

// Parses the text of one label file into tracks of the given sequence; name is used in messages.
formats::TracksFile ParseKittiLabels(const std::string& text, const std::string& sequence,
                                     const std::string& name);

}  // namespace trajcast::firmware_sim

#endif  // TRAJCAST_FIRMWARE_SIM_KITTI_H_
