#include "bench/runtime/peer.h"

std::vector<trajcast::bench::PeerEntry> trajcast::bench::TorchPeers() {
  return {{"torch", "libtorch", nullptr, "not written yet"}};
}
