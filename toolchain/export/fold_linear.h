// The schema 1.6 fold of the linear Flatten form (fold.h, FoldModel): a network Conv1D* -> Flatten
// -> Dense+ whose layers are all linear is one affine map of the window, and an ensemble of such
// joint or independent members one network set. Internal to the exporter's folding library.
#ifndef TRAJCAST_TOOLCHAIN_EXPORT_FOLD_LINEAR_H_
#define TRAJCAST_TOOLCHAIN_EXPORT_FOLD_LINEAR_H_

#include <cstddef>
#include <vector>

#include "formats/model_file.h"

namespace trajcast::exporter::internal {

// Conv1D* -> Flatten -> Dense+ (schema 1.6), every layer linear.
bool CanFoldFlatten(const formats::NetworkSpec& net);

// The affine map y = M x + c of a CanFoldFlatten network over its input [T][J] flattened (J = 2, or
// 4 with boxes), composed in double: M [out][T * J] row-major, c [out].
struct Affine {
  size_t in = 0, out = 0;
  std::vector<double> M, c;
};
Affine AffineOf(const formats::NetworkSpec& net, size_t T, size_t J);

// Flatten -> one Dense (T * J -> out) holding the map, rounded once to float.
std::vector<formats::LayerSpec> FlattenDense(const Affine& a);

// The network input channels of the spec: 2, or 4 with box inputs.
size_t InputChannels(const formats::ModelSpec& spec);

// Whether an ensemble (ensemble_size > 1, joint or independent) has only CanFoldFlatten networks:
// the mean of the members' positions is then the shared denormalisation of the mean of their maps
// (the iterative rollout is not linear in the members: each feeds back its own predictions).
bool CollapsesEnsemble(const formats::ModelSpec& spec);

// Network j of the collapsed set: the exact average, in double, of every member's network j.
formats::NetworkSpec AverageMembers(const formats::ModelSpec& spec, size_t j);

}  // namespace trajcast::exporter::internal

#endif  // TRAJCAST_TOOLCHAIN_EXPORT_FOLD_LINEAR_H_
