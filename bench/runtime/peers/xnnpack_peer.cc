#include "bench/runtime/peer.h"

std::vector<trajcast::bench::PeerEntry> trajcast::bench::XnnpackPeers() {
  return {{"xnnpack", "XNNPACK", nullptr, "not written yet"}};
}
