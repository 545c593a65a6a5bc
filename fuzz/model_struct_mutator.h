// The structure-aware mutator of the model_struct target, in three files: model_struct_pack.cc
// (the packer, which writes what the FlatBuffers object API cannot, and the raw-word corruption),
// model_struct_ops.cc (changes inside one layer's op table) and model_struct_mutator.cc (seeds,
// model-level mutations, libFuzzer's entry points).
// Both work on the object API of a copy of the schema (namespace trajcast::fuzzschema, generated
// by fuzz/CMakeLists.txt), so no class is defined twice. libFuzzer builds only.
#ifndef TRAJCAST_FUZZ_MODEL_STRUCT_MUTATOR_H_
#define TRAJCAST_FUZZ_MODEL_STRUCT_MUTATOR_H_

#include <cstdint>
#include <random>
#include <vector>

#include "trajcast_model_fuzz_generated.h"

namespace trajcast::fuzz::model_struct {

namespace fs = ::trajcast::fuzzschema;

class Rng {
 public:
  explicit Rng(unsigned int seed) : g_(seed) {}
  uint32_t Below(uint32_t n) { return n == 0 ? 0 : static_cast<uint32_t>(g_() % n); }
  bool OneIn(uint32_t n) { return Below(n) == 0; }
  uint32_t Raw() { return static_cast<uint32_t>(g_()); }

 private:
  std::mt19937 g_;
};

// Counts and dimensions at and around every limit the runtime states.
uint32_t LimitValue(Rng& r, uint32_t current);
// NaN, infinities, extremes, denormals, signed zeros, or raw bits.
float OddFloat(Rng& r);

// One structural change the object API cannot express, applied while packing. Vectors (of any
// element type) and optional tables are numbered in packing order; layers from 0 (union type),
// a layer's op table as 1000 + layer.
struct Twist {
  enum Kind { kNone, kVectorAbsent, kVectorEmpty, kVectorShort, kVectorLong, kTableAbsent, kUnionType } kind = kNone;
  uint32_t index = 0;
  uint8_t union_type = 0;  // kUnionType: the type byte written
};
Twist PickTwist(Rng& r);

// Packs m with the twist applied (r draws the odd values a long vector gets).
std::vector<uint8_t> Pack(const fs::ModelT& m, const Twist& twist, Rng& r);

// Overwrites one 16- or 32-bit word of a packed model: an offset, vtable entry, vector length or
// scalar found by walking the buffer (or any aligned word), with a limit, a nearby value or the
// distance to another object.
void CorruptRaw(Rng& r, std::vector<uint8_t>& bytes);

// ---- changes inside one layer's op table (model_struct_ops.cc) ----
// A weights or bias vector of the layer's op (a static empty one for an op without them).
std::vector<float>& PickVector(Rng& r, fs::LayerT& l);
// A layer of a random network (null when there is none); *net_out receives the network.
fs::LayerT* PickLayer(Rng& r, fs::ModelT& m, fs::NetworkT** net_out = nullptr);
// Sets a Conv1D's or Dense's output width and resizes what follows so the chain stays valid.
void Reshape(Rng& r, fs::NetworkT& n);
// A small folded op for alpha steps: window 1..4, out channels 1..4, 1..3 kernels, consistent.
fs::FoldedConvPoolT SmallFolded(Rng& r, uint32_t alpha);
// One field of a folded op of the model (none when it has no folded op).
void MutateFolded(Rng& r, fs::ModelT& m);
// The weight type or binary16 weights of a Dense of the model.
void MutateDenseWeights(Rng& r, fs::ModelT& m);

}  // namespace trajcast::fuzz::model_struct

#endif  // TRAJCAST_FUZZ_MODEL_STRUCT_MUTATOR_H_
