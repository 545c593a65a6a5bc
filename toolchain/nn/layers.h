// The per-layer kernels of the CNN's forward and backward passes (internal to trajcast_nn).
// Row-major buffers; a[b*T + t][c] is step t of window b, channel c.
#ifndef TRAJCAST_TOOLCHAIN_NN_LAYERS_H_
#define TRAJCAST_TOOLCHAIN_NN_LAYERS_H_

#include <cstdint>

#include "toolchain/nn/cnn.h"
#include "toolchain/nn/thread_pool.h"

namespace trajcast::nn::detail {

// col[b*T + t][k*C + c] = a[b*T + t + k - pad][c], zero outside the sequence; pad = (kernel-1)/2.
void Im2Col(const float* a, Index batch, Index steps, Index channels, Index kernel, float* col,
            int threads);
// The adjoint of Im2Col: da[b*T + s][c] = sum over (t, k) with t + k - pad = s of dcol[..].
void Col2Im(const float* dcol, Index batch, Index steps, Index channels, Index kernel, float* da,
            int threads);
// pooled[b][c] = max over t of a[b*T + t][c], argmax[b][c] its first index (the runtime's rule).
void MaxPool(const float* a, Index batch, Index steps, Index channels, float* pooled,
             int32_t* argmax);
void ApplyRelu(Matrix& m);
// d *= (activation > 0): the ReLU gradient, taken from the layer's output.
void MaskRelu(Matrix& d, const Matrix& activation);
// The loss of outputs y against targets t (same shape, [B][2*S]) as LossSpec defines it, summed
// in double; with grad, *grad = d(loss)/dy. Throws on kAde scales that are not finite and > 0.
double EvalLoss(const Matrix& y, const Matrix& t, const LossSpec& spec, Matrix* grad);

}  // namespace trajcast::nn::detail

#endif  // TRAJCAST_TOOLCHAIN_NN_LAYERS_H_
