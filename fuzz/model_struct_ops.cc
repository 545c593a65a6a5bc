// The structure-aware mutator's changes inside one layer's op table (model_struct_mutator.h):
// reshapes that keep a chain valid, every field of the folded op, the weight types of folded and
// Dense weights. Every draw from the Rng is in a fixed order, so a seed gives the same mutation.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzz/model_struct_mutator.h"
#include "toolchain/export/fold.h"

namespace trajcast::fuzz::model_struct {
namespace {

fs::FoldedConvPoolT* PickFolded(Rng& r, fs::ModelT& m) {
  std::vector<fs::FoldedConvPoolT*> all;
  for (auto& n : m.networks) {
    for (auto& l : n->layers) {
      if (auto* f = l->op.AsFoldedConvPool()) all.push_back(f);
    }
  }
  return all.empty() ? nullptr : all[r.Below(static_cast<uint32_t>(all.size()))];
}

// The folded op's weight type: converted consistently, switched alone, or an unknown value.
void MutateFoldedWeightType(Rng& r, fs::FoldedConvPoolT* f) {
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
}

// int8: converted consistently, then a scale or a q at an odd value, or the scales' count off
// by one, or scales beside another weight type.
void MutateFoldedInt8(Rng& r, fs::FoldedConvPoolT* f) {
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
}

}  // namespace

std::vector<float>& PickVector(Rng& r, fs::LayerT& l) {
  static std::vector<float> none;
  none.clear();
  if (auto* c = l.op.AsConv1D()) return r.OneIn(2) ? c->weights : c->bias;
  if (auto* d = l.op.AsDense()) return r.OneIn(2) ? d->weights : d->bias;
  if (auto* f = l.op.AsFoldedConvPool()) return r.OneIn(2) ? f->kernels : f->bias;
  return none;
}

fs::LayerT* PickLayer(Rng& r, fs::ModelT& m, fs::NetworkT** net_out) {
  if (m.networks.empty()) return nullptr;
  fs::NetworkT& n = *m.networks[r.Below(static_cast<uint32_t>(m.networks.size()))];
  if (net_out) *net_out = &n;
  if (n.layers.empty()) return nullptr;
  return n.layers[r.Below(static_cast<uint32_t>(n.layers.size()))].get();
}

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

// Schema 1.7 trimmed kernels: the untrimmed layout spelled out (first taps 0, rows k x window x
// in_channels: valid), then perhaps one entry off by one, a vector short, or one of the two alone.
void MutateFoldedTrim(Rng& r, fs::FoldedConvPoolT* f) {
  const uint32_t kernels = f->out_channels ? static_cast<uint32_t>(f->bias.size() / f->out_channels) : 0;
  if (kernels > 4096) return;
  if (f->kernel_first_row.empty() || r.OneIn(3)) {
    f->kernel_first_tap.assign(kernels, 0);
    f->kernel_first_row.resize(kernels + 1);
    for (uint32_t k = 0; k <= kernels; ++k) f->kernel_first_row[k] = k * f->window * f->in_channels;
  }
  auto& taps = f->kernel_first_tap;
  auto& rows = f->kernel_first_row;
  switch (r.Below(6)) {
    case 0: break;
    case 1: if (!taps.empty()) taps[r.Below(static_cast<uint32_t>(taps.size()))] += 1; break;
    case 2: if (!rows.empty()) rows[r.Below(static_cast<uint32_t>(rows.size()))] += r.OneIn(2) ? 1 : f->in_channels; break;
    case 3: if (!rows.empty()) rows.pop_back(); break;
    case 4: taps.clear(); break;
    case 5: if (rows.size() > 1) rows[rows.size() - 1] = LimitValue(r, rows.back()); break;
  }
}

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
  switch (r.Below(11)) {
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
    case 5: MutateFoldedWeightType(r, f); break;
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
    case 9: MutateFoldedInt8(r, f); break;
    case 10: MutateFoldedTrim(r, f); break;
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

}  // namespace trajcast::fuzz::model_struct
