// Writes a model file with random weights for manual replays until trained models exist:
//   firmware_sim_make_test_model paper OUT.tcm   the paper's CNN (alpha 25, beta 50, joint head)
//   firmware_sim_make_test_model small OUT.tcm   the tests' small model (alpha 8, beta 14)
// Random weights: latency and work figures are real, accuracy figures are meaningless.
#include <cstdio>
#include <exception>
#include <string>

#include "formats/atomic_file.h"
#include "formats/model_file.h"
#include "tests/support/model_fixtures.h"

int main(int argc, char** argv) {
  if (argc != 3 || (std::string(argv[1]) != "paper" && std::string(argv[1]) != "small")) {
    std::fprintf(stderr, "usage: %s paper|small OUT.tcm\n", argv[0]);
    return 2;
  }
  try {
    trajcast::formats::ModelSpec spec = std::string(argv[1]) == "paper"
                                            ? trajcast::testing::PaperJointModel()
                                            : trajcast::testing::SmallModel(trajcast::testing::SmallModelOptions());
    spec.provenance.method = std::string("random weights (firmware_sim_make_test_model ") + argv[1] + ")";
    trajcast::formats::WriteFileAtomically(argv[2], trajcast::formats::BuildModelFile(spec));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
