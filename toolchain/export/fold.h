// Exact folding of the paper's linear CNN (the exporter's step between a trained model and the
// file). With linear activations every output position t of the last conv layer is an affine map
// of the input window [t - window_left, t - window_left + window) (the receptive field: 15 steps
// for 7 layers of kernel 3). Positions whose window reaches past either end differ because of the
// zero padding; interior positions share one kernel, stored once. After the global max pool the
// linear dense chain is one matrix. Everything is computed in double precision and rounded once
// (to float32, binary16 or int8 with FoldOptions::weights; the dense layers to float32 or binary16).
//
// Plain C++ and formats::ModelSpec only (no Eigen, no OpenCV): host tools and the benchmark
// harness use it as well as `trajcast export`.
#ifndef TRAJCAST_TOOLCHAIN_EXPORT_FOLD_H_
#define TRAJCAST_TOOLCHAIN_EXPORT_FOLD_H_

#include <cstdint>

#include "formats/model_file.h"

namespace trajcast::exporter {

struct FoldOptions {
  // Storage of the folded conv kernels: Float32, Float16 (reduced precision, half the bytes) or
  // Int8 (a quarter of the bytes, symmetric, one scale per kernel and output channel); errors
  // measured in tests/export/fold_test.cc and documented in the README.
  formats::WeightType weights = formats::WeightType::kFloat32;
  // Order of the folded kernels: Blocked16, the order the SIMD kernels stream them
  // ([C/16][num_kernels][window][2][16]), or Plain ([num_kernels][window][2][C]). Blocked16 needs
  // C % 16 == 0; FoldModel stores Plain otherwise. TapPairs4 (schema 1.6) is the Cortex-M7 order:
  // int8 kernels in the pairs its SMLAD kernel reads (C % 4 == 0, even input channels) and, with
  // reduced_dense, int8 Dense layers (one scale per output); fp32/fp16 kernels and Conv1D layers
  // as with Blocked16.
  formats::WeightLayout layout = formats::WeightLayout::kBlocked16;
  // Fold a Dense chain whose activations are all linear into one Dense (else it is kept).
  bool fold_dense = true;
  // With Float16 or Int8 kernels, store the Dense layers of every folded network in binary16 too:
  // half the bytes of the folded paper model's 1024 x 50 head, which a forecast reads from L2
  // after the kernels have streamed through it (int8 with Int8 kernels in the TapPairs4 order).
  bool reduced_dense = true;
  // Store each folded kernel without the taps none of its positions reads (schema 1.7,
  // TrimFoldedKernels): the edge kernels' taps that fall outside the sequence, 25 % of the folded
  // paper model. False writes every kernel's whole window (what a 1.6 runtime reads).
  bool trim_taps = true;
};

// Whether a network folds exactly: Conv1D+ (all linear) -> GlobalMaxPool1D -> Dense*, or (schema
// 1.6) Conv1D* -> Flatten -> Dense+ with every layer linear (one affine map of the window).
bool CanFold(const formats::NetworkSpec& net);
// Whether every network of the model folds.
bool CanFold(const formats::ModelSpec& spec);

// The model with every network that CanFold replaced by FoldedConvPool -> Dense (or the original
// Dense chain when it has a ReLU or fold_dense is false), or, for the linear Flatten form, by
// Flatten -> ONE Dense [2 * output_steps][alpha * C] (the whole stack's matrix, computed in double
// and rounded once; binary16 with reduced_dense and fp16/int8 weights); other networks are copied
// unchanged. An ensemble (ensemble_size K > 1, joint or independent) whose networks are all of the
// linear Flatten form collapses to one network set (ensemble_size 1): network j is the exact
// average in double of the members' network j matrices, rounded once (the iterative rollout is
// not linear in the members, so its ensembles are kept). Input channels: C = 2, or 4 with boxes.
// schema_minor becomes kSchemaMinor. Throws std::runtime_error when a Float16 weight (kernel or, with
// reduced_dense, dense) overflows.
formats::ModelSpec FoldModel(const formats::ModelSpec& spec, const FoldOptions& options = {});

// Every plain Conv1D of the model (the layer form) stored in `layout`: Blocked16
// ([out/16][kernel][in][16], what the runtime's outer-product conv kernels stream) where
// out % 16 == 0, the rest left plain; Plain turns blocked layers back. Same numbers, other order.
void PackConvLayers(formats::ModelSpec* spec, formats::WeightLayout layout = formats::WeightLayout::kBlocked16);

// A FoldedConvPool layer stored untrimmed, rewritten so that each kernel keeps only the taps
// [first, end) its positions read inside the sequence (the hull over its positions): sets
// kernel_first_tap / kernel_first_row and moves the weights (whichever vector the type uses) into
// the trimmed rows, same layout, same values. A layer already trimmed is left as it is.
void TrimFoldedKernels(formats::LayerSpec* folded);

// IEEE 754 binary16 bits of f, rounded to nearest even (overflow gives infinity).
uint16_t FloatToHalf(float f);

}  // namespace trajcast::exporter

#endif  // TRAJCAST_TOOLCHAIN_EXPORT_FOLD_H_
