// numpy's float32 np.sin/np.cos as they run on an x86 CPU with AVX2+FMA3 (numpy >= 1.22,
// loops_trigonometric.dispatch.c.src): Cody-Waite reduction by pi/2 and minimax polynomials with
// fused multiply-adds, glibc beyond |x| = 71476.0625 (cos) / 117435.992 (sin). Up to 1.49 ULP off
// the true value, so it is NOT glibc's cosf/sinf; Gymnasium's Acrobot reset observation uses it.
#pragma once

namespace batchirl {

float numpy_cos_f32(float x);
float numpy_sin_f32(float x);

}  // namespace batchirl
