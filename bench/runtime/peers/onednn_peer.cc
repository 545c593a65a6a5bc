#include "bench/runtime/peer.h"

std::vector<trajcast::bench::PeerEntry> trajcast::bench::OnednnPeers() {
  return {{"onednn", "oneDNN", nullptr, "not written yet"}};
}
