#include "bench/runtime/peer.h"

std::vector<trajcast::bench::PeerEntry> trajcast::bench::OrtPeers() {
  return {{"ort", "ONNX Runtime", nullptr, "not written yet"}};
}
