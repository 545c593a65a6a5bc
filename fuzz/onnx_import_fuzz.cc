// The ONNX importer (toolchain/onnx, `trajcast import onnx`) on any bytes: ReadOnnx throws
// std::runtime_error or returns a model with at least one network; a model it returns builds into
// a model file or is refused with std::runtime_error (never a crash), and one that builds is served
// by the runtime and evaluated by the double-precision reference without a crash. Seeds: WriteOnnx
// of the tests' fixture models (make_seeds.cc).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "toolchain/onnx/onnx.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace tx = trajcast::onnx_io;
  const std::vector<uint8_t> bytes(data, data + size);  // exact size: reads past the end are caught
  tx::OnnxModel model;
  try {
    model = tx::ReadOnnx(bytes, "fuzz.onnx");
  } catch (const std::runtime_error&) {
    return 0;
  }
  FUZZ_CHECK(!model.spec.networks.empty());
  FUZZ_CHECK(model.input_channels == 2 || model.input_channels == 4);
  std::vector<std::string> notes;
  std::vector<uint8_t> file;
  try {
    file = tx::BuildModel(model, true, &notes);
  } catch (const std::runtime_error&) {
    return 0;
  }
  const tx::Windows w = tx::MakeWindows(1, model.spec.alpha, model.input_channels, 1);
  try {
    const std::vector<float> got = tx::RuntimeForecasts(file, w);
    FUZZ_CHECK(got.size() == 2 * size_t{model.spec.beta - model.spec.alpha});
    const std::vector<double> want = tx::ReferenceForecasts(bytes, model, w);
    FUZZ_CHECK(want.size() == got.size());
  } catch (const std::runtime_error&) {
  }
  return 0;
}
