// Structure-aware mutation of model files for the model_struct target (libFuzzer builds only).
//
// A candidate that verifies is unpacked with the FlatBuffers object API (model_struct_mutator.h),
// mutated field by field, and packed again by our own packer (model_struct_pack.cc). With some
// chance the stored scratch size is then fixed up with the runtime's planner so the mutant gets
// past the arena check and is forecast, and with some chance one raw word of the packed bytes is
// overwritten (offsets pointing anywhere). Candidates that do not verify are byte-mutated by
// libFuzzer or restarted from one of the seed models: every seed of fuzz_support.h, layer form
// and folded (FoldedConvPool, fp32 and fp16), so both network forms are mutated.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "fuzz/model_struct_mutator.h"
#include "toolchain/export/fold.h"
#include "trajcast/planning.h"

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

namespace {

namespace fb = ::flatbuffers;
namespace fs = ::trajcast::fuzzschema;
using trajcast::fuzz::model_struct::CorruptRaw;
using trajcast::fuzz::model_struct::LimitValue;
using trajcast::fuzz::model_struct::OddFloat;
using trajcast::fuzz::model_struct::Pack;
using trajcast::fuzz::model_struct::PickTwist;
using trajcast::fuzz::model_struct::Rng;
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

// ---- field-by-field mutations ---------------------------------------------------------------

std::vector<float>& PickVector(Rng& r, fs::LayerT& l) {
  static std::vector<float> none;
  none.clear();
  if (auto* c = l.op.AsConv1D()) return r.OneIn(2) ? c->weights : c->bias;
  if (auto* d = l.op.AsDense()) return r.OneIn(2) ? d->weights : d->bias;
  if (auto* f = l.op.AsFoldedConvPool()) return r.OneIn(2) ? f->kernels : f->bias;
  return none;
}

fs::LayerT* PickLayer(Rng& r, fs::ModelT& m, fs::NetworkT** net_out = nullptr) {
  if (m.networks.empty()) return nullptr;
  fs::NetworkT& n = *m.networks[r.Below(static_cast<uint32_t>(m.networks.size()))];
  if (net_out) *net_out = &n;
  if (n.layers.empty()) return nullptr;
  return n.layers[r.Below(static_cast<uint32_t>(n.layers.size()))].get();
}

// Sets a Conv1D's or Dense's output width and resizes what follows so the chain stays valid.
void Reshape(Rng& r, fs::NetworkT& n) {
  if (n.layers.empty()) return;
  const uint32_t i = r.Below(static_cast<uint32_t>(n.layers.size()));
  const uint32_t width = r.OneIn(4) ? LimitValue(r, 4) % 40 : 1 + r.Below(12);
  auto fill = [&](std::vector<float>& v, size_t count) {
    if (count > (size_t{1} << 16)) return;  // a mutated dimension elsewhere: leave it wrong
    v.resize(count);
    for (float& x : v) x = static_cast<float>(r.Below(2001)) / 1000.0f - 1.0f;
  };
  if (auto* c = n.layers[i]->op.AsConv1D()) {
    c->out_channels = width;
    fill(c->weights, size_t{width} * c->kernel_size * c->in_channels);
    fill(c->bias, width);
  } else if (auto* d = n.layers[i]->op.AsDense()) {
    d->out_features = width;
    fill(d->weights, size_t{width} * d->in_features);
    fill(d->bias, width);
  } else if (auto* f = n.layers[i]->op.AsFoldedConvPool()) {
    const size_t kernels = f->out_channels ? f->bias.size() / f->out_channels : 0;
    f->out_channels = width;
    const size_t count = kernels * f->window * f->in_channels * width;
    if (f->weight_type == fs::WeightType::Float16) {
      if (count > (size_t{1} << 16)) return;
      f->kernels_f16.resize(count);
      for (uint16_t& h : f->kernels_f16) h = trajcast::exporter::FloatToHalf(static_cast<float>(r.Below(2001)) / 1000.0f - 1.0f);
    } else if (f->weight_type == fs::WeightType::Int8) {
      if (count > (size_t{1} << 16)) return;
      f->kernels_i8.resize(count);
      for (int8_t& q : f->kernels_i8) q = static_cast<int8_t>(static_cast<int>(r.Below(255)) - 127);
      f->kernel_scales.assign(kernels * width, 0.01f);
    } else {
      fill(f->kernels, count);
    }
    fill(f->bias, kernels * width);
  } else {
    return;
  }
  for (size_t j = i + 1; j < n.layers.size(); ++j) {  // the next weighted layer takes the new width
    if (auto* c = n.layers[j]->op.AsConv1D()) {
      c->in_channels = width;
      fill(c->weights, size_t{c->out_channels} * c->kernel_size * width);
      return;
    }
    if (auto* d = n.layers[j]->op.AsDense()) {
      d->in_features = width;
      fill(d->weights, size_t{d->out_features} * width);
      return;
    }
  }
}

fs::FoldedConvPoolT* PickFolded(Rng& r, fs::ModelT& m) {
  std::vector<fs::FoldedConvPoolT*> all;
  for (auto& n : m.networks) {
    for (auto& l : n->layers) {
      if (auto* f = l->op.AsFoldedConvPool()) all.push_back(f);
    }
  }
  return all.empty() ? nullptr : all[r.Below(static_cast<uint32_t>(all.size()))];
}

// A small folded op for alpha steps: window 1..4, out channels 1..4, 1..3 kernels, consistent.
fs::FoldedConvPoolT SmallFolded(Rng& r, uint32_t alpha) {
  fs::FoldedConvPoolT f;
  f.steps = alpha;
  f.in_channels = 2;
  f.out_channels = 1 + r.Below(4);
  f.window = 1 + r.Below(4);
  f.window_left = r.Below(f.window);
  const uint32_t kernels = 1 + r.Below(3);
  for (uint32_t t = 0; t < alpha && t < 4096; ++t) f.kernel_of_step.push_back(r.Below(kernels));
  f.kernels.assign(size_t{kernels} * f.window * f.in_channels * f.out_channels, 0.125f);
  f.bias.assign(size_t{kernels} * f.out_channels, 0.0f);
  return f;
}

// Every field of the folded op: shapes at their limits, kernel indices out of range, the weight
// type switched with or without its weights, odd binary16 values, and int8 kernels with odd
// scales.
void MutateFolded(Rng& r, fs::ModelT& m) {
  fs::FoldedConvPoolT* f = PickFolded(r, m);
  if (!f) return;
  switch (r.Below(10)) {
    case 0: f->steps = r.OneIn(2) ? m.alpha + (r.OneIn(2) ? 1 : -1) : LimitValue(r, f->steps); break;
    case 1: f->window = LimitValue(r, f->window); break;
    case 2: {
      const uint32_t v[] = {0, f->window - 1, f->window, f->window + 1, LimitValue(r, f->window_left)};
      f->window_left = v[r.Below(5)];
      break;
    }
    case 3: {
      uint32_t& v = r.OneIn(2) ? f->in_channels : f->out_channels;
      v = LimitValue(r, v);
      break;
    }
    case 4: {  // kernel_of_step: an index at or past num_kernels, or the wrong length
      const uint32_t kernels = f->out_channels ? static_cast<uint32_t>(f->bias.size() / f->out_channels) : 0;
      auto& ks = f->kernel_of_step;
      switch (r.Below(3)) {
        case 0: if (!ks.empty()) ks[r.Below(static_cast<uint32_t>(ks.size()))] = r.OneIn(2) ? kernels : LimitValue(r, kernels); break;
        case 1: if (!ks.empty()) ks.pop_back(); break;
        case 2: ks.push_back(0); break;
      }
      break;
    }
    case 5: {  // the weight type: converted consistently, switched alone, or an unknown value
      const uint32_t k = r.Below(3);
      if (k == 0 && f->weight_type == fs::WeightType::Float32) {
        f->kernels_f16.clear();
        for (float w : f->kernels) f->kernels_f16.push_back(trajcast::exporter::FloatToHalf(w));
        f->kernels.clear();
        f->weight_type = fs::WeightType::Float16;
      } else if (k == 0) {
        f->kernels.assign(f->kernels_f16.size(), 0.5f);
        f->kernels_f16.clear();
        f->weight_type = fs::WeightType::Float32;
      } else if (k == 1) {
        f->weight_type = f->weight_type == fs::WeightType::Float32 ? fs::WeightType::Float16 : fs::WeightType::Float32;
      } else {
        const int8_t odd[] = {2, 3, 0x7F, -1, -128};
        f->weight_type = static_cast<fs::WeightType>(odd[r.Below(5)]);
      }
      break;
    }
    case 6: {  // binary16 NaN / infinity / subnormal / largest finite, or both weight vectors present
      auto& h = f->kernels_f16;
      if (!h.empty() && !r.OneIn(4)) {
        const uint16_t odd[] = {0x7E00, 0xFE00, 0x7C00, 0xFC00, 0x0001, 0x7BFF, 0x8000};
        h[r.Below(static_cast<uint32_t>(h.size()))] = odd[r.Below(7)];
      } else if (f->kernels.empty()) {
        f->kernels.assign(h.size(), 0.25f);
      } else {
        f->kernels_f16.assign(f->kernels.size(), 0x3C00);
      }
      break;
    }
    case 7: {  // bias of another number of kernels
      // Capped: out_channels may already be mutated to its limit, and a 16 GB bias is the
      // mutator running out of memory, not a finding.
      const size_t c = std::min<size_t>(f->out_channels ? f->out_channels : 1, 4096);
      f->bias.resize(r.OneIn(2) ? f->bias.size() + c : (f->bias.size() >= c ? f->bias.size() - c : 0), 0.0f);
      break;
    }
    case 8: *f = SmallFolded(r, r.OneIn(4) ? LimitValue(r, m.alpha) % 300 : m.alpha); break;
    case 9: {  // int8: converted consistently, then a scale or a q at an odd value, or the
               // scales' count off by one, or scales beside another weight type
      if (f->weight_type != fs::WeightType::Int8 && f->kernels.size() <= (size_t{1} << 16)) {
        f->kernels_i8.clear();
        for (float w : f->kernels) {  // the mutants' weights may be NaN or infinite (then q = 0 or +-127)
          const float q = std::isnan(w) ? 0.0f : std::max(-127.0f, std::min(127.0f, w * 127.0f));
          f->kernels_i8.push_back(static_cast<int8_t>(q));
        }
        f->kernels.clear();
        f->kernels_f16.clear();
        f->kernel_scales.assign(f->bias.size(), 1.0f / 127.0f);
        f->weight_type = fs::WeightType::Int8;
      }
      auto& s = f->kernel_scales;
      switch (r.Below(6)) {
        case 0: break;  // a valid int8 op
        case 1: if (!s.empty()) s[r.Below(static_cast<uint32_t>(s.size()))] = r.OneIn(2) ? -1.0f : std::nanf(""); break;
        case 2: if (!s.empty()) s[r.Below(static_cast<uint32_t>(s.size()))] = r.OneIn(2) ? 0.0f : 3.4e38f; break;
        case 3: if (!f->kernels_i8.empty()) f->kernels_i8[r.Below(static_cast<uint32_t>(f->kernels_i8.size()))] = -128; break;
        case 4:
          if (r.OneIn(2) || s.empty()) {
            s.push_back(1.0f);
          } else {
            s.pop_back();
          }
          break;
        case 5: f->weight_type = r.OneIn(2) ? fs::WeightType::Float32 : fs::WeightType::Float16; break;
      }
      break;
    }
  }
}

// A Dense's weight type (binary16 weights): converted consistently either way, the
// type switched alone, an undefined type (Int8 and beyond), both vectors present, an odd half, the
// half vector's length off by one.
void MutateDenseWeights(Rng& r, fs::ModelT& m) {
  fs::LayerT* l = PickLayer(r, m);
  fs::DenseT* d = l ? l->op.AsDense() : nullptr;
  if (!d) return;
  auto& h = d->weights_f16;
  switch (r.Below(6)) {
    case 0:
      if (d->weight_type == fs::WeightType::Float32) {
        h.clear();
        for (float w : d->weights) h.push_back(trajcast::exporter::FloatToHalf(w));
        d->weights.clear();
        d->weight_type = fs::WeightType::Float16;
      } else {
        d->weights.assign(h.size(), 0.5f);
        h.clear();
        d->weight_type = fs::WeightType::Float32;
      }
      break;
    case 1: d->weight_type = d->weight_type == fs::WeightType::Float32 ? fs::WeightType::Float16 : fs::WeightType::Float32; break;
    case 2: {
      const int8_t odd[] = {2, 3, 0x7F, -1, -128};
      d->weight_type = static_cast<fs::WeightType>(odd[r.Below(5)]);
      break;
    }
    case 3:
      if (h.empty()) {
        h.assign(d->weights.size(), 0x3C00);
      } else {
        d->weights.assign(h.size(), 0.25f);
      }
      break;
    case 4:
      if (!h.empty()) {
        const uint16_t odd[] = {0x7E00, 0xFE00, 0x7C00, 0xFC00, 0x0001, 0x7BFF, 0x8000};
        h[r.Below(static_cast<uint32_t>(h.size()))] = odd[r.Below(7)];
      }
      break;
    case 5:
      if (r.OneIn(2) && !h.empty()) {
        h.pop_back();
      } else {
        h.push_back(0x3C00);
      }
      break;
  }
}

void MutateOnce(Rng& r, fs::ModelT& m) {
  switch (r.Below(21)) {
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
    case 6: {  // networks: remove, duplicate, swap, clear
      auto& nets = m.networks;
      const uint32_t n = static_cast<uint32_t>(nets.size());
      switch (r.Below(4)) {
        case 0: if (n) nets.erase(nets.begin() + r.Below(n)); break;
        case 1: if (n && n < 70) nets.push_back(std::make_unique<fs::NetworkT>(*nets[r.Below(n)])); break;
        case 2: if (n > 1) std::swap(nets[r.Below(n)], nets[r.Below(n)]); break;
        case 3: nets.clear(); break;
      }
      break;
    }
    case 7: {  // tiling: first_step / output_steps
      if (m.networks.empty()) break;
      fs::NetworkT& n = *m.networks[r.Below(static_cast<uint32_t>(m.networks.size()))];
      if (r.OneIn(2)) {
        n.first_step = r.OneIn(2) ? n.first_step + (r.OneIn(2) ? 1 : -1) : LimitValue(r, n.first_step);
      } else {
        n.output_steps = r.OneIn(2) ? n.output_steps + (r.OneIn(2) ? 1 : -1) : LimitValue(r, n.output_steps);
      }
      break;
    }
    case 8: {  // layers: remove, duplicate, swap, insert a pool or a copy from another network
      fs::NetworkT* net = nullptr;
      PickLayer(r, m, &net);
      if (!net) break;
      auto& ls = net->layers;
      const uint32_t n = static_cast<uint32_t>(ls.size());
      switch (r.Below(5)) {
        case 0: if (n) ls.erase(ls.begin() + r.Below(n)); break;
        case 1: if (n && n < 70) ls.insert(ls.begin() + r.Below(n + 1), std::make_unique<fs::LayerT>(*ls[r.Below(n)])); break;
        case 2: if (n > 1) std::swap(ls[r.Below(n)], ls[r.Below(n)]); break;
        case 3: {  // a pool, or a folded op (where it belongs or not)
          auto op = std::make_unique<fs::LayerT>();
          if (r.OneIn(2)) {
            op->op.Set(fs::GlobalMaxPool1DT());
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
      break;
    }
    case 9: {  // dimensions at their limits, weights resized to match or not
      fs::LayerT* l = PickLayer(r, m);
      if (!l) break;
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
      break;
    }
    case 10: {
      fs::LayerT* l = PickLayer(r, m);
      const int8_t a[] = {0, 1, 2, -1, 127, -128};
      const auto act = static_cast<fs::Activation>(a[r.Below(6)]);
      if (!l) break;
      if (auto* c = l->op.AsConv1D()) c->activation = act;
      if (auto* d = l->op.AsDense()) d->activation = act;
      break;
    }
    case 18:
    case 19: MutateFolded(r, m); break;
    case 20: MutateDenseWeights(r, m); break;
    case 11: {  // NaN / inf / huge / denormal weights
      fs::LayerT* l = PickLayer(r, m);
      if (!l) break;
      auto& v = PickVector(r, *l);
      if (!v.empty()) v[r.Below(static_cast<uint32_t>(v.size()))] = OddFloat(r);
      break;
    }
    case 12: {  // vectors of the wrong length
      fs::LayerT* l = PickLayer(r, m);
      if (!l) break;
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
      break;
    }
    case 13: {  // union table absent, or a different layer kind in the same place
      fs::LayerT* l = PickLayer(r, m);
      if (!l) break;
      switch (r.Below(5)) {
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
      break;
    }
    case 14: {  // normalisation: absent, wrong lengths, zero / negative / NaN / denormal std; input features
      if (r.OneIn(5)) {
        m.normalization.reset();
        break;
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
        case 4: {  // input features: the box list (with 4 statistics), one dropped, an odd one, none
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
          break;
        }
      }
      break;
    }
    case 15: {  // provenance: absent, odd strings, unsorted or duplicate metric keys
      if (r.OneIn(3)) {
        m.provenance.reset();
        break;
      }
      if (!m.provenance) m.provenance = std::make_unique<fs::ProvenanceT>();
      auto metric = std::make_unique<fs::MetricT>();
      metric->name = r.OneIn(2) ? "ade" : std::string(r.Below(40), static_cast<char>(r.Below(256)));
      metric->value = static_cast<double>(OddFloat(r));
      m.provenance->metrics.push_back(std::move(metric));
      m.provenance->settings_json = std::string(r.Below(64), '\0');
      break;
    }
    case 16: {  // a consistent reshape: new widths that still chain
      if (m.networks.empty()) break;
      Reshape(r, *m.networks[r.Below(static_cast<uint32_t>(m.networks.size()))]);
      break;
    }
    case 17: {  // independent blocks: move one boundary
      if (m.networks.size() < 2) break;
      const uint32_t i = r.Below(static_cast<uint32_t>(m.networks.size()) - 1);
      fs::NetworkT& a = *m.networks[i];
      fs::NetworkT& b = *m.networks[i + 1];
      const int d = r.OneIn(2) ? 1 : -1;
      a.output_steps += d;
      b.first_step += d;
      b.output_steps -= d;
      break;
    }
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
