// The host model-file reader the toolchain uses (trajcast inspect, eval): formats::ParseModelFile
// on any bytes throws std::runtime_error or returns a spec; a spec it returns serialises again
// (with its stored scratch size forced, so semantic rejects do not matter) and reads back equal.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "fuzz/fuzz_support.h"

namespace {

using trajcast::formats::LayerSpec;
using trajcast::formats::ModelSpec;

bool SameFloats(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

bool SameSpec(const ModelSpec& a, const ModelSpec& b) {
  if (a.schema_major != b.schema_major || a.schema_minor != b.schema_minor || a.alpha != b.alpha ||
      a.beta != b.beta || a.strategy != b.strategy || a.scratch_arena_bytes != b.scratch_arena_bytes ||
      a.networks.size() != b.networks.size()) {
    return false;
  }
  for (size_t n = 0; n < a.networks.size(); ++n) {
    const auto& x = a.networks[n];
    const auto& y = b.networks[n];
    if (x.first_step != y.first_step || x.output_steps != y.output_steps || x.layers.size() != y.layers.size()) return false;
    for (size_t i = 0; i < x.layers.size(); ++i) {
      const LayerSpec& l = x.layers[i];
      const LayerSpec& m = y.layers[i];
      if (l.kind != m.kind || l.in != m.in || l.out != m.out || l.kernel_size != m.kernel_size ||
          l.activation != m.activation || !SameFloats(l.weights, m.weights) || !SameFloats(l.bias, m.bias)) {
        return false;
      }
    }
  }
  return a.provenance.tool_version == b.provenance.tool_version && a.provenance.method == b.provenance.method &&
         a.provenance.metrics.size() == b.provenance.metrics.size();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // An exact-size heap copy, as a file read would give, so reads past the end are caught.
  std::vector<uint8_t> bytes(data, data + size);
  ModelSpec spec;
  try {
    spec = trajcast::formats::ParseModelFile(bytes);
  } catch (const std::runtime_error&) {
    return 0;
  }
  const std::vector<uint8_t> again = trajcast::formats::BuildModelFile(spec, spec.scratch_arena_bytes);
  ModelSpec back;
  try {
    back = trajcast::formats::ParseModelFile(again);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "a re-serialised spec does not read back: %s\n", e.what());
    FUZZ_CHECK(false);
  }
  FUZZ_CHECK(SameSpec(spec, back));
  return 0;
}
