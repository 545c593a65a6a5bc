// The structure-aware mutator of the model_struct target, in two files: model_struct_pack.cc
// (the packer, which writes what the FlatBuffers object API cannot, and the raw-word corruption)
// and model_struct_mutator.cc (seeds, field-by-field mutations, libFuzzer's entry points).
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

}  // namespace trajcast::fuzz::model_struct

#endif  // TRAJCAST_FUZZ_MODEL_STRUCT_MUTATOR_H_
