// trajcast import kitti --labels DIR --out tracks.csv [--classes Car,Van,Truck]; `import onnx`: import_onnx.cc
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <sstream>

#include "formats/tracks_csv.h"
#include "toolchain/cli/commands.h"
#include "formats/kitti_labels.h"

namespace trajcast::cli {
namespace {

struct ImportKittiOptions {
  std::string labels, out;
  std::vector<std::string> classes = formats::DefaultKittiClasses();
};

void RunImportKitti(const ImportKittiOptions& o) {
  const formats::TracksFile file = formats::ImportKittiDirectory(o.labels, o.classes);
  size_t rows = 0;
  for (const auto& t : file.tracks) rows += t.observations.size();
  size_t runs50 = formats::SplitIntoRuns(file, 50).size();
  formats::WriteTracksCsv(o.out, file);
  std::cout << "imported " << file.tracks.size() << " tracks (" << rows << " observations) into " << o.out
            << "; " << runs50 << " gap-free runs of at least 50 frames\n";
}

}  // namespace

void SetupImportCommand(CLI::App& app) {
  CLI::App* imp = app.add_subcommand("import", "Convert trajectories (KITTI labels) to a tracks CSV, or an ONNX model to a model file");
  imp->require_subcommand(1);
  auto opt = std::make_shared<ImportKittiOptions>();
  CLI::App* kitti = imp->add_subcommand("kitti", "KITTI tracking labels (label_02/NNNN.txt) to a tracks CSV "
                                                 "(box centres in pixels, one track per sequence and id)");
  kitti->add_option("--labels", opt->labels, "directory of KITTI label files NNNN.txt")->required()->check(CLI::ExistingDirectory);
  kitti->add_option("--out", opt->out, "tracks CSV to write")->required();
  kitti->add_option("--classes", opt->classes, "object types to keep (case-insensitive)")->delimiter(',')->capture_default_str();
  kitti->callback([opt] { RunImportKitti(*opt); });
  SetupImportOnnxCommand(*imp);
}

}  // namespace trajcast::cli
