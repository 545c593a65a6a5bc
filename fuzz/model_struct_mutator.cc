// Structure-aware mutation of model files for the model_struct target (libFuzzer builds only).
//
// A candidate that verifies is unpacked with the FlatBuffers object API (model_struct_mutator.h),
// mutated field by field, and packed again by our own packer (model_struct_pack.cc). With some
// chance the stored scratch size is then fixed up with the runtime's planner so the mutant gets
// past the arena check and is forecast, and with some chance one raw word of the packed bytes is
// overwritten (offsets pointing anywhere). Candidates that do not verify are byte-mutated by
// libFuzzer or restarted from one of the seed models: every seed of fuzz_support.h, layer form
// and folded (FoldedConvPool, fp32, fp16 and int8), so both network forms are mutated.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "fuzz/model_struct_mutator.h"
#include "trajcast/planning.h"

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

namespace {

namespace fb = ::flatbuffers;
namespace fs = ::trajcast::fuzzschema;
using trajcast::fuzz::model_struct::CorruptRaw;
using trajcast::fuzz::model_struct::LimitValue;
using trajcast::fuzz::model_struct::MutateDenseWeights;
using trajcast::fuzz::model_struct::MutateFolded;
using trajcast::fuzz::model_struct::OddFloat;
using trajcast::fuzz::model_struct::Pack;
using trajcast::fuzz::model_struct::PickLayer;
using trajcast::fuzz::model_struct::PickTwist;
using trajcast::fuzz::model_struct::PickVector;
using trajcast::fuzz::model_struct::Reshape;
using trajcast::fuzz::model_struct::Rng;
using trajcast::fuzz::model_struct::SmallFolded;
using trajcast::fuzz::model_struct::Twist;

// ---- seeds ----------------------------------------------------------------------------------

const std::vector<std::vector<uint8_t>>& Seeds() {
  static const std::vector<std::vector<uint8_t>> seeds = [] {
    std::vector<std::vector<uint8_t>> s;
    for (const auto& spec : trajcast::fuzz::SeedModelSpecs()) s.push_back(trajcast::formats::BuildModelFile(spec));
    return s;
  }();
  return seeds;
}

std::unique_ptr<fs::ModelT> Unpack(const uint8_t* data, size_t size) {
  if (size < 8 || !fs::ModelBufferHasIdentifier(data)) return nullptr;
  // Copy for alignment: the verifier and accessors expect the buffer aligned as built.
  std::vector<uint64_t> aligned((size + 7) / 8);
  std::memcpy(aligned.data(), data, size);
  const auto* p = reinterpret_cast<const uint8_t*>(aligned.data());
  fb::Verifier v(p, size, 16, 100000);
  if (!fs::VerifyModelBuffer(v)) return nullptr;
  std::unique_ptr<fs::ModelT> m(fs::GetModel(p)->UnPack());
  // A known union type without its table unpacks to a null value, which the object API's copy
  // constructor dereferences: make it NONE (packing twists write "type without table" anyway).
  for (auto& n : m->networks) {
    for (auto& l : n->layers) {
      if (l->op.value == nullptr) l->op.type = fs::LayerOp::NONE;
    }
  }
  return m;
}

// ---- model-level mutations (inside one op: model_struct_ops.cc) ----------------------------

// The file's header fields: versions, alpha, beta, strategy, the stored scratch size (cases 0-5
// of MutateOnce's draw).
void MutateHeader(Rng& r, fs::ModelT& m, uint32_t which) {
  switch (which) {
    case 0:
      m.schema_major = static_cast<uint16_t>(r.OneIn(2) ? r.Below(3) : r.Raw());
      m.schema_minor = static_cast<uint16_t>(r.Raw());
      break;
    case 1: m.alpha = LimitValue(r, m.alpha); break;
    case 2: m.beta = r.OneIn(2) ? LimitValue(r, m.beta) : m.alpha + LimitValue(r, m.beta - m.alpha); break;
    case 3: {  // the window changes, the horizon stays: still a valid model
      const uint32_t horizon = m.beta - m.alpha;
      m.alpha = r.OneIn(4) ? LimitValue(r, m.alpha) : 1 + r.Below(trajcast::kMaxAlpha);
      m.beta = m.alpha + horizon;
      break;
    }
    case 4: {
      const uint8_t s[] = {0, 1, 2, 3, 0x7F, 0x80, 0xFF};
      m.strategy = static_cast<fs::Strategy>(s[r.Below(sizeof s)]);
      break;
    }
    case 5: {
      const uint64_t v[] = {0, m.scratch_arena_bytes + 16, m.scratch_arena_bytes - 16, ~uint64_t{0},
                            uint64_t{1} << 32, r.Raw()};
      m.scratch_arena_bytes = v[r.Below(6)];
      break;
    }
  }
}

// Networks: remove, duplicate, swap, clear.
void MutateNetworkList(Rng& r, fs::ModelT& m) {
  auto& nets = m.networks;
  const uint32_t n = static_cast<uint32_t>(nets.size());
  switch (r.Below(4)) {
    case 0: if (n) nets.erase(nets.begin() + r.Below(n)); break;
    case 1: if (n && n < 70) nets.push_back(std::make_unique<fs::NetworkT>(*nets[r.Below(n)])); break;
    case 2: if (n > 1) std::swap(nets[r.Below(n)], nets[r.Below(n)]); break;
    case 3: nets.clear(); break;
  }
}

// Tiling: one network's first_step or output_steps.
void MutateTiling(Rng& r, fs::ModelT& m) {
  if (m.networks.empty()) return;
  fs::NetworkT& n = *m.networks[r.Below(static_cast<uint32_t>(m.networks.size()))];
  if (r.OneIn(2)) {
    n.first_step = r.OneIn(2) ? n.first_step + (r.OneIn(2) ? 1 : -1) : LimitValue(r, n.first_step);
  } else {
    n.output_steps = r.OneIn(2) ? n.output_steps + (r.OneIn(2) ? 1 : -1) : LimitValue(r, n.output_steps);
  }
}

// Layers: remove, duplicate, swap, insert a pool or a copy from another network.
void MutateLayerList(Rng& r, fs::ModelT& m) {
  fs::NetworkT* net = nullptr;
  PickLayer(r, m, &net);
  if (!net) return;
  auto& ls = net->layers;
  const uint32_t n = static_cast<uint32_t>(ls.size());
  switch (r.Below(5)) {
    case 0: if (n) ls.erase(ls.begin() + r.Below(n)); break;
    case 1: if (n && n < 70) ls.insert(ls.begin() + r.Below(n + 1), std::make_unique<fs::LayerT>(*ls[r.Below(n)])); break;
    case 2: if (n > 1) std::swap(ls[r.Below(n)], ls[r.Below(n)]); break;
    case 3: {  // a pool, a Flatten (1.6) or a folded op (where it belongs or not)
      auto op = std::make_unique<fs::LayerT>();
      const uint32_t kind = r.Below(3);
      if (kind == 0) {
        op->op.Set(fs::GlobalMaxPool1DT());
      } else if (kind == 1) {
        op->op.Set(fs::FlattenT());
      } else {
        op->op.Set(SmallFolded(r, m.alpha));
      }
      ls.insert(ls.begin() + r.Below(n + 1), std::move(op));
      break;
    }
    case 4: {
      fs::LayerT* other = PickLayer(r, m);
      if (other && n < 70) ls.insert(ls.begin() + r.Below(n + 1), std::make_unique<fs::LayerT>(*other));
      break;
    }
  }
}

// Dimensions at their limits, weights resized to match or not.
void MutateDimensions(Rng& r, fs::ModelT& m) {
  fs::LayerT* l = PickLayer(r, m);
  if (!l) return;
  const bool resize = r.OneIn(2);
  if (auto* c = l->op.AsConv1D()) {
    uint32_t* f[] = {&c->in_channels, &c->out_channels, &c->kernel_size};
    uint32_t& v = *f[r.Below(3)];
    v = LimitValue(r, v);
    const uint64_t count = uint64_t{c->out_channels} * c->kernel_size * c->in_channels;
    if (resize && count < 4096 && c->out_channels < 4096) c->weights.assign(count, 0.25f), c->bias.assign(c->out_channels, 0.0f);
  } else if (auto* d = l->op.AsDense()) {
    uint32_t* f[] = {&d->in_features, &d->out_features};
    uint32_t& v = *f[r.Below(2)];
    v = LimitValue(r, v);
    const uint64_t count = uint64_t{d->out_features} * d->in_features;
    if (resize && count < 4096 && d->out_features < 4096) d->weights.assign(count, 0.25f), d->bias.assign(d->out_features, 0.0f);
  }
}

void MutateActivation(Rng& r, fs::ModelT& m) {
  fs::LayerT* l = PickLayer(r, m);
  const int8_t a[] = {0, 1, 2, -1, 127, -128};
  const auto act = static_cast<fs::Activation>(a[r.Below(6)]);
  if (!l) return;
  if (auto* c = l->op.AsConv1D()) c->activation = act;
  if (auto* d = l->op.AsDense()) d->activation = act;
}

// NaN / inf / huge / denormal weights.
void MutateWeightValue(Rng& r, fs::ModelT& m) {
  fs::LayerT* l = PickLayer(r, m);
  if (!l) return;
  auto& v = PickVector(r, *l);
  if (!v.empty()) v[r.Below(static_cast<uint32_t>(v.size()))] = OddFloat(r);
}

// Vectors of the wrong length.
void MutateVectorLength(Rng& r, fs::ModelT& m) {
  fs::LayerT* l = PickLayer(r, m);
  if (!l) return;
  auto& v = PickVector(r, *l);
  switch (r.Below(4)) {
    case 0: v.clear(); break;
    case 1: if (!v.empty()) v.pop_back(); break;
    case 2: v.push_back(0.5f); break;
    case 3:
      if (v.size() < 2048) {
        const std::vector<float> copy = v;  // (inserting a vector's own range into it is undefined)
        v.insert(v.end(), copy.begin(), copy.end());
      }
      break;
  }
}

// Union table absent, or a different layer kind in the same place.
void MutateLayerKind(Rng& r, fs::ModelT& m) {
  fs::LayerT* l = PickLayer(r, m);
  if (!l) return;
  switch (r.Below(6)) {
    case 5: l->op.Set(fs::FlattenT()); break;  // schema 1.6
    case 4: l->op.Set(SmallFolded(r, m.alpha)); break;
    case 0: l->op.Reset(); break;  // NONE
    case 1:  // (the type without its table is a packing twist, kTableAbsent)
    case 2: l->op.Set(fs::GlobalMaxPool1DT()); break;
    case 3: {
      fs::DenseT d;
      d.in_features = 1 + r.Below(8);
      d.out_features = 2 * (1 + r.Below(4));
      d.weights.assign(size_t{d.in_features} * d.out_features, 0.1f);
      d.bias.assign(d.out_features, 0.0f);
      l->op.Set(std::move(d));
      break;
    }
  }
}

// Input features: the box list (with 4 statistics), one dropped, an odd one, none.
void MutateInputFeatures(Rng& r, fs::ModelT& m, fs::NormalizationT& z) {
  auto& f = m.input_features;
  switch (r.Below(4)) {
    case 0:
      f = {fs::InputFeature::X, fs::InputFeature::Y, fs::InputFeature::BoxWidth, fs::InputFeature::BoxHeight};
      z.input_mean.resize(4, 0.0f);
      z.input_std.resize(4, 1.0f);
      break;
    case 1: if (!f.empty()) f.pop_back(); break;
    case 2: f.push_back(static_cast<fs::InputFeature>(r.Raw())); break;
    case 3: f.clear(); break;
  }
}

// Normalisation: absent, wrong lengths, zero / negative / NaN / denormal std; input features.
void MutateNormalization(Rng& r, fs::ModelT& m) {
  if (r.OneIn(5)) {
    m.normalization.reset();
    return;
  }
  if (!m.normalization) m.normalization = std::make_unique<fs::NormalizationT>();
  fs::NormalizationT& z = *m.normalization;
  std::vector<float>* v[] = {&z.input_mean, &z.input_std, &z.output_mean, &z.output_std};
  std::vector<float>& x = *v[r.Below(4)];
  switch (r.Below(5)) {
    case 0: x.resize(r.Below(4)); break;
    case 1: if (!x.empty()) x[r.Below(static_cast<uint32_t>(x.size()))] = OddFloat(r); break;
    case 2: x = {OddFloat(r), OddFloat(r)}; break;
    case 3: z.relative_to_last = !z.relative_to_last; break;
    case 4: MutateInputFeatures(r, m, z); break;
  }
}

// Provenance: absent, odd strings, unsorted or duplicate metric keys.
void MutateProvenance(Rng& r, fs::ModelT& m) {
  if (r.OneIn(3)) {
    m.provenance.reset();
    return;
  }
  if (!m.provenance) m.provenance = std::make_unique<fs::ProvenanceT>();
  auto metric = std::make_unique<fs::MetricT>();
  metric->name = r.OneIn(2) ? "ade" : std::string(r.Below(40), static_cast<char>(r.Below(256)));
  metric->value = static_cast<double>(OddFloat(r));
  m.provenance->metrics.push_back(std::move(metric));
  m.provenance->settings_json = std::string(r.Below(64), '\0');
}

// Independent blocks: move one boundary.
void MoveBlockBoundary(Rng& r, fs::ModelT& m) {
  if (m.networks.size() < 2) return;
  const uint32_t i = r.Below(static_cast<uint32_t>(m.networks.size()) - 1);
  fs::NetworkT& a = *m.networks[i];
  fs::NetworkT& b = *m.networks[i + 1];
  const int d = r.OneIn(2) ? 1 : -1;
  a.output_steps += d;
  b.first_step += d;
  b.output_steps -= d;
}

// Schema 1.6 ensemble_size: an odd count (0, a non-divisor, above the cap, raw), or a valid
// ensemble made by repeating the network list as more members (then mutated further).
void MutateEnsemble(Rng& r, fs::ModelT& m) {
  const uint32_t n = static_cast<uint32_t>(m.networks.size());
  switch (r.Below(3)) {
    case 0: {
      const uint32_t v[] = {0, 1, 2, 3, n, n + 1, trajcast::kMaxEnsembleSize + 1, static_cast<uint32_t>(r.Raw())};
      m.ensemble_size = v[r.Below(8)];
      break;
    }
    case 1:
    case 2: {
      const uint32_t members = m.ensemble_size == 0 ? 1 : m.ensemble_size;
      if (n == 0 || n % members != 0 || n > 16) break;
      const uint32_t per = n / members;
      for (uint32_t i = 0; i < per; ++i) m.networks.push_back(std::make_unique<fs::NetworkT>(*m.networks[i]));
      m.ensemble_size = members + 1;
      break;
    }
  }
}

// One mutation of the model, its kind drawn first.
void MutateOnce(Rng& r, fs::ModelT& m) {
  const uint32_t which = r.Below(22);
  switch (which) {
    case 0: case 1: case 2: case 3: case 4: case 5: MutateHeader(r, m, which); break;
    case 6: MutateNetworkList(r, m); break;
    case 7: MutateTiling(r, m); break;
    case 8: MutateLayerList(r, m); break;
    case 9: MutateDimensions(r, m); break;
    case 10: MutateActivation(r, m); break;
    case 11: MutateWeightValue(r, m); break;
    case 12: MutateVectorLength(r, m); break;
    case 13: MutateLayerKind(r, m); break;
    case 14: MutateNormalization(r, m); break;
    case 15: MutateProvenance(r, m); break;
    case 16:  // a consistent reshape: new widths that still chain
      if (!m.networks.empty()) Reshape(r, *m.networks[r.Below(static_cast<uint32_t>(m.networks.size()))]);
      break;
    case 17: MoveBlockBoundary(r, m); break;
    case 18:
    case 19: MutateFolded(r, m); break;
    case 20: MutateDenseWeights(r, m); break;
    case 21: MutateEnsemble(r, m); break;
  }
}

// Sets scratch_arena_bytes to what the runtime plans, so the mutant reaches Init and Forecast.
void FixScratch(fs::ModelT& m, const std::vector<uint8_t>& packed) {
  trajcast::fuzz::ExactBuffer aligned(packed.data(), packed.size(), trajcast::kModelAlignment);
  uint64_t planned = 0;
  if (trajcast::planning::PlanScratchBytes(aligned.data(), aligned.size(), &planned) == trajcast::Status::kOk) {
    m.scratch_arena_bytes = planned;
  }
}

size_t Emit(const std::vector<uint8_t>& bytes, uint8_t* data, size_t max_size) {
  if (bytes.size() > max_size) return 0;
  std::memcpy(data, bytes.data(), bytes.size());
  return bytes.size();
}

std::vector<uint8_t> MutateModel(Rng& r, fs::ModelT& m) {
  for (uint32_t i = 0, n = 1 + r.Below(3); i < n; ++i) MutateOnce(r, m);
  const Twist twist = PickTwist(r);
  unsigned int pack_seed = r.Raw();
  auto pack = [&] {
    Rng pr(pack_seed);  // the same twist packs the same way twice
    return Pack(m, twist, pr);
  };
  std::vector<uint8_t> bytes = pack();
  if (!r.OneIn(4)) {
    FixScratch(m, bytes);
    bytes = pack();
  }
  if (r.OneIn(5)) CorruptRaw(r, bytes);
  return bytes;
}

}  // namespace

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size, unsigned int seed) {
  Rng r(seed);
  std::unique_ptr<fs::ModelT> m = Unpack(data, size);
  if (!m) {
    if (r.OneIn(3)) return LLVMFuzzerMutate(data, size, max_size);
    const auto& seeds = Seeds();
    const std::vector<uint8_t>& seed_model = seeds[r.Below(static_cast<uint32_t>(seeds.size()))];
    m = Unpack(seed_model.data(), seed_model.size());
    if (!m) return LLVMFuzzerMutate(data, size, max_size);
  }
  const std::vector<uint8_t> bytes = MutateModel(r, *m);
  const size_t n = Emit(bytes, data, max_size);
  return n ? n : LLVMFuzzerMutate(data, size, max_size);
}

// Cross-over: the header and normalisation of one model with networks of the other.
extern "C" size_t LLVMFuzzerCustomCrossOver(const uint8_t* data1, size_t size1, const uint8_t* data2, size_t size2,
                                            uint8_t* out, size_t max_out_size, unsigned int seed) {
  Rng r(seed);
  std::unique_ptr<fs::ModelT> a = Unpack(data1, size1);
  std::unique_ptr<fs::ModelT> b = Unpack(data2, size2);
  if (!a || !b || b->networks.empty()) return 0;
  if (r.OneIn(2)) {
    a->networks = std::move(b->networks);
  } else {
    a->networks.push_back(std::make_unique<fs::NetworkT>(*b->networks[r.Below(static_cast<uint32_t>(b->networks.size()))]));
  }
  Twist none;
  Rng pr(r.Raw());
  std::vector<uint8_t> bytes = Pack(*a, none, pr);
  FixScratch(*a, bytes);
  bytes = Pack(*a, none, pr);
  return Emit(bytes, out, max_out_size);
}
