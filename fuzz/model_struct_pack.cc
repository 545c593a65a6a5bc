// The model_struct mutator's packer and raw-word corruption (see model_struct_mutator.h).
//
// The packer writes a mutated object-API model back to bytes, and can write what the object API
// cannot: a vector present but empty, absent, one short or one long; a table absent; a union
// type that disagrees with its table. It packs every op of the schema, the folded op
// (FoldedConvPool) and the input features included.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "fuzz/model_struct_mutator.h"
#include "trajcast/forecaster.h"

namespace trajcast::fuzz::model_struct {

namespace {
namespace fb = ::flatbuffers;
}  // namespace

// Counts and dimensions at and around every limit the runtime states.
uint32_t LimitValue(Rng& r, uint32_t current) {
  const uint32_t choices[] = {0u, 1u, 2u, 3u, current - 1, current + 1, current * 2,
                              trajcast::kMaxAlpha, trajcast::kMaxAlpha + 1, trajcast::kMaxHorizon - 1,
                              trajcast::kMaxChannels, trajcast::kMaxChannels + 1, trajcast::kMaxKernelSize,
                              trajcast::kMaxKernelSize + 1, trajcast::kMaxLayersPerNetwork + 1,
                              0x7FFFFFFFu, 0x80000000u, 0x80000001u, 0xFFFFFFFEu, 0xFFFFFFFFu};
  const uint32_t n = sizeof choices / sizeof choices[0];
  const uint32_t k = r.Below(n + 2);
  if (k < n) return choices[k];
  return k == n ? r.Below(20) : r.Raw();
}

float OddFloat(Rng& r) {
  using L = std::numeric_limits<float>;
  const float choices[] = {L::quiet_NaN(), -L::quiet_NaN(), L::infinity(), -L::infinity(), L::max(), -L::max(),
                           L::min(), L::denorm_min(), -L::denorm_min(), -0.0f, 0.0f, 1e30f, -1e30f, 1e-30f, 1.0f};
  const uint32_t n = sizeof choices / sizeof choices[0];
  const uint32_t k = r.Below(n + 1);
  if (k < n) return choices[k];
  const uint32_t bits = r.Raw();
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

namespace {

class Packer {
 public:
  Packer(const Twist& t, Rng& r) : twist_(t), rng_(r) {}

  std::vector<uint8_t> Pack(const fs::ModelT& m) {
    std::vector<fb::Offset<fs::Network>> nets;
    for (const auto& n : m.networks) nets.push_back(Network(*n));
    const auto nets_vec = TableVector(nets);
    fb::Offset<fs::Normalization> norm = 0;
    if (m.normalization && !DropTable()) {
      const fs::NormalizationT& z = *m.normalization;
      const auto im = Vec(z.input_mean), is = Vec(z.input_std);
      const auto om = Vec(z.output_mean), os = Vec(z.output_std);
      norm = fs::CreateNormalization(b_, z.relative_to_last, im, is, om, os);
    }
    fb::Offset<fs::Provenance> prov = 0;
    if (m.provenance && !DropTable()) {
      const fs::ProvenanceT& p = *m.provenance;
      const auto tv = Str(p.tool_version), cu = Str(p.created_utc), sha = Str(p.training_data_sha256);
      const auto me = Str(p.method), sj = Str(p.settings_json);
      std::vector<fb::Offset<fs::Metric>> metrics;
      for (const auto& mt : p.metrics) {
        const auto name = Str(mt->name);
        metrics.push_back(fs::CreateMetric(b_, name, mt->value));
      }
      const auto mv = TableVector(metrics);
      prov = fs::CreateProvenance(b_, tv, cu, sha, me, sj, mv);
    }
    const auto features = Vec(m.input_features);  // packed last: earlier twist indices keep their meaning
    const auto model = fs::CreateModel(b_, m.schema_major, m.schema_minor, m.alpha, m.beta, m.strategy, nets_vec,
                                       norm, m.scratch_arena_bytes, prov, features, m.ensemble_size);
    fs::FinishModelBuffer(b_, model);
    return std::vector<uint8_t>(b_.GetBufferPointer(), b_.GetBufferPointer() + b_.GetSize());
  }

 private:
  bool Hit(Twist::Kind k, uint32_t index) const { return twist_.kind == k && twist_.index == index; }
  bool DropTable() { return Hit(Twist::kTableAbsent, table_++); }

  fb::Offset<fb::String> Str(const std::string& s) { return s.empty() ? 0 : b_.CreateString(s); }

  float Odd(float) { return OddFloat(rng_); }
  uint32_t Odd(uint32_t) { return LimitValue(rng_, 0); }
  fs::InputFeature Odd(fs::InputFeature) { return static_cast<fs::InputFeature>(rng_.Raw()); }  // any byte
  int8_t Odd(int8_t) {  // int8 kernels: the value without a symmetric partner, the ends, raw
    const int8_t q[] = {-128, 127, -127, 0, static_cast<int8_t>(rng_.Raw())};
    return q[rng_.Below(5)];
  }
  uint16_t Odd(uint16_t) {  // NaN, infinity, the largest finite half, a subnormal, or raw bits
    const uint16_t h[] = {0x7E00, 0xFC00, 0x7C00, 0x7BFF, 0x0001, 0x8000, static_cast<uint16_t>(rng_.Raw())};
    return h[rng_.Below(7)];
  }

  // A vector of scalars (float weights, uint32 indices, binary16 bits), twisted when its turn.
  template <typename T>
  fb::Offset<fb::Vector<T>> Vec(const std::vector<T>& v) {
    const uint32_t k = vector_++;
    if (twist_.index == k) {
      switch (twist_.kind) {
        case Twist::kVectorAbsent: return 0;
        case Twist::kVectorEmpty: return b_.CreateVector(static_cast<const T*>(nullptr), 0);
        case Twist::kVectorShort: return b_.CreateVector(v.data(), v.empty() ? 0 : v.size() - 1);
        case Twist::kVectorLong: {
          std::vector<T> w = v;
          w.push_back(Odd(T{}));
          return b_.CreateVector(w);
        }
        default: break;
      }
    }
    return v.empty() ? 0 : b_.CreateVector(v);
  }

  template <typename T>
  fb::Offset<fb::Vector<fb::Offset<T>>> TableVector(const std::vector<fb::Offset<T>>& v) {
    const uint32_t k = vector_++;
    if (twist_.index == k) {
      switch (twist_.kind) {
        case Twist::kVectorAbsent: return 0;
        case Twist::kVectorEmpty: return b_.CreateVector(std::vector<fb::Offset<T>>());
        case Twist::kVectorShort: return b_.CreateVector(v.data(), v.empty() ? 0 : v.size() - 1);
        case Twist::kVectorLong:
          if (!v.empty()) {
            std::vector<fb::Offset<T>> w = v;
            w.push_back(v.front());  // the same table twice
            return b_.CreateVector(w);
          }
          break;
        default: break;
      }
    }
    return v.empty() ? 0 : b_.CreateVector(v);
  }

  fb::Offset<fs::Network> Network(const fs::NetworkT& n) {
    std::vector<fb::Offset<fs::Layer>> layers;
    for (const auto& l : n.layers) layers.push_back(Layer(*l));
    const auto lv = TableVector(layers);
    return fs::CreateNetwork(b_, n.first_step, n.output_steps, lv);
  }

  fb::Offset<fs::Layer> Layer(const fs::LayerT& l) {
    const uint32_t k = layer_++;
    fb::Offset<void> value = 0;
    switch (l.op.type) {
      case fs::LayerOp::Conv1D:
        if (const fs::Conv1DT* c = l.op.AsConv1D()) {
          const auto w = Vec(c->weights);
          const auto bias = Vec(c->bias);
          value = fs::CreateConv1D(b_, c->in_channels, c->out_channels, c->kernel_size, c->activation, w, bias).Union();
        }
        break;
      case fs::LayerOp::Dense:
        if (const fs::DenseT* d = l.op.AsDense()) {
          const auto w = Vec(d->weights);
          const auto bias = Vec(d->bias);
          // Packed only when present, so files without it keep every later vector's twist index.
          const auto w16 = d->weights_f16.empty() ? fb::Offset<fb::Vector<uint16_t>>() : Vec(d->weights_f16);
          value = fs::CreateDense(b_, d->in_features, d->out_features, d->activation, w, bias, d->weight_type, w16)
                      .Union();
        }
        break;
      case fs::LayerOp::GlobalMaxPool1D:
        if (l.op.AsGlobalMaxPool1D()) value = fs::CreateGlobalMaxPool1D(b_).Union();
        break;
      case fs::LayerOp::FoldedConvPool:
        if (const fs::FoldedConvPoolT* f = l.op.AsFoldedConvPool()) value = Folded(*f).Union();
        break;
      case fs::LayerOp::Flatten:  // schema 1.6
        if (l.op.AsFlatten()) value = fs::CreateFlatten(b_).Union();
        break;
      default:
        break;  // NONE or a type this copy of the schema does not know: no table
    }
    fs::LayerOp type = l.op.type;
    if (Hit(Twist::kUnionType, k)) type = static_cast<fs::LayerOp>(twist_.union_type);
    if (Hit(Twist::kTableAbsent, 1000 + k)) value = 0;
    return fs::CreateLayer(b_, type, value);
  }

  // Every field of the folded op, vectors first (a builder cannot nest them).
  fb::Offset<fs::FoldedConvPool> Folded(const fs::FoldedConvPoolT& f) {
    const auto kernel_of_step = Vec(f.kernel_of_step);
    const auto kernels = Vec(f.kernels);
    const auto kernels_f16 = Vec(f.kernels_f16);
    const auto bias = Vec(f.bias);
    // Packed only when present, so files without them keep every later vector's twist index.
    const auto kernels_i8 = f.kernels_i8.empty() ? fb::Offset<fb::Vector<int8_t>>() : Vec(f.kernels_i8);
    const auto kernel_scales = f.kernel_scales.empty() ? fb::Offset<fb::Vector<float>>() : Vec(f.kernel_scales);
    const auto first_tap = f.kernel_first_tap.empty() ? fb::Offset<fb::Vector<uint32_t>>() : Vec(f.kernel_first_tap);
    const auto first_row = f.kernel_first_row.empty() ? fb::Offset<fb::Vector<uint32_t>>() : Vec(f.kernel_first_row);
    fs::FoldedConvPoolBuilder fb(b_);
    fb.add_steps(f.steps);
    fb.add_in_channels(f.in_channels);
    fb.add_out_channels(f.out_channels);
    fb.add_window(f.window);
    fb.add_window_left(f.window_left);
    fb.add_kernel_of_step(kernel_of_step);
    fb.add_weight_type(f.weight_type);
    fb.add_kernels(kernels);
    fb.add_kernels_f16(kernels_f16);
    fb.add_bias(bias);
    // Fields the schema added later, after the ones above (the layout was not packed before 1.4:
    // blocked seeds went in as plain).
    fb.add_weight_layout(f.weight_layout);
    fb.add_kernels_i8(kernels_i8);
    fb.add_kernel_scales(kernel_scales);
    fb.add_kernel_first_tap(first_tap);  // schema 1.7
    fb.add_kernel_first_row(first_row);
    return fb.Finish();
  }

  fb::FlatBufferBuilder b_{4096};
  Twist twist_;
  Rng& rng_;
  uint32_t vector_ = 0, table_ = 0, layer_ = 0;
};

}  // namespace

std::vector<uint8_t> Pack(const fs::ModelT& m, const Twist& twist, Rng& r) { return Packer(twist, r).Pack(m); }

Twist PickTwist(Rng& r) {
  Twist t;
  if (!r.OneIn(3)) return t;
  const Twist::Kind kinds[] = {Twist::kVectorAbsent, Twist::kVectorEmpty, Twist::kVectorShort, Twist::kVectorLong,
                               Twist::kTableAbsent, Twist::kUnionType};
  t.kind = kinds[r.Below(6)];
  t.index = r.Below(40);
  if (t.kind == Twist::kTableAbsent && r.OneIn(2)) t.index = 1000 + r.Below(30);  // a layer's op table
  if (t.kind == Twist::kUnionType) {
    const uint8_t types[] = {0, 1, 2, 3, 4, 5, 0x7F, 0xFF};  // 4: FoldedConvPool
    t.union_type = types[r.Below(sizeof types)];
    t.index = r.Below(30);
  }
  return t;
}

namespace {

// Positions of every table start, vtable entry, field, vector length and union type in a
// verified buffer: where a raw overwrite is most likely to slip past or trip the verifier.
struct Walker {
  const uint8_t* base;
  std::vector<uint32_t> pos;
  void At(const void* p) { pos.push_back(static_cast<uint32_t>(static_cast<const uint8_t*>(p) - base)); }
  void Table(const void* t) {
    if (!t) return;
    const auto* table = reinterpret_cast<const fb::Table*>(t);
    At(t);
    const uint8_t* vt = table->GetVTable();
    At(vt);
    const uint16_t vsize = fb::ReadScalar<uint16_t>(vt);
    for (uint16_t i = 4; i + 2 <= vsize; i += 2) {
      At(vt + i);
      const uint16_t off = fb::ReadScalar<uint16_t>(vt + i);
      if (off) At(static_cast<const uint8_t*>(t) + off);
    }
  }
  template <typename V>
  void Vec(const V* v) {
    if (v) At(v);
  }
  void Model(const fs::Model* m) {
    At(base);
    Table(m);
    Vec(m->networks());
    if (m->networks()) {
      for (const fs::Network* n : *m->networks()) {
        Table(n);
        Vec(n->layers());
        if (!n->layers()) continue;
        for (const fs::Layer* l : *n->layers()) {
          Table(l);
          if (const auto* c = l->op_as_Conv1D()) {
            Table(c);
            Vec(c->weights());
            Vec(c->bias());
          } else if (const auto* d = l->op_as_Dense()) {
            Table(d);
            Vec(d->weights());
            Vec(d->bias());
            Vec(d->weights_f16());
          } else if (const auto* g = l->op_as_GlobalMaxPool1D()) {
            Table(g);
          } else if (const auto* fl = l->op_as_Flatten()) {
            Table(fl);
          } else if (const auto* f = l->op_as_FoldedConvPool()) {
            Table(f);
            Vec(f->kernel_of_step());
            Vec(f->kernels());
            Vec(f->kernels_f16());
            Vec(f->bias());
            Vec(f->kernels_i8());
            Vec(f->kernel_scales());
            Vec(f->kernel_first_tap());
            Vec(f->kernel_first_row());
          }
        }
      }
    }
    if (const auto* z = m->normalization()) {
      Table(z);
      Vec(z->input_mean());
      Vec(z->input_std());
      Vec(z->output_mean());
      Vec(z->output_std());
    }
    if (const auto* p = m->provenance()) {
      Table(p);
      Vec(p->metrics());
      Vec(p->tool_version());
    }
  }
};

}  // namespace

void CorruptRaw(Rng& r, std::vector<uint8_t>& bytes) {
  if (bytes.size() < 8) return;
  std::vector<uint64_t> aligned((bytes.size() + 7) / 8);
  std::memcpy(aligned.data(), bytes.data(), bytes.size());
  const auto* p = reinterpret_cast<const uint8_t*>(aligned.data());
  Walker w{p, {}};
  fb::Verifier v(p, bytes.size(), 16, 100000);
  if (fs::VerifyModelBuffer(v)) w.Model(fs::GetModel(p));
  const auto size = static_cast<uint32_t>(bytes.size());
  const uint32_t at = w.pos.empty() || r.OneIn(8) ? r.Below(size - 3) & ~3u : w.pos[r.Below(static_cast<uint32_t>(w.pos.size()))];
  if (at + 4 > size) return;
  uint32_t old;
  std::memcpy(&old, bytes.data() + at, 4);
  uint32_t value;
  switch (r.Below(9)) {
    case 0: value = 0; break;
    case 1: value = 0xFFFFFFFFu; break;
    case 2: value = 0x7FFFFFFFu; break;
    case 3: value = size - at; break;       // to the end of the buffer
    case 4: value = size - at - 4; break;   // to the last word
    case 5: value = old + 4 * (r.OneIn(2) ? 1 : -1); break;
    case 6: value = old ^ (1u << r.Below(32)); break;
    case 7: {  // an offset to another object of the file, forward or backward
      const uint32_t to = w.pos.empty() ? r.Below(size) : w.pos[r.Below(static_cast<uint32_t>(w.pos.size()))];
      value = to - at;
      break;
    }
    default: value = r.Raw(); break;
  }
  const uint32_t width = r.OneIn(3) ? 2 : 4;  // vtable entries and voffsets are 16-bit
  std::memcpy(bytes.data() + at, &value, width);
}

}  // namespace trajcast::fuzz::model_struct
