#include "batchirl/env/numpy_float32_trig.h"

#include <cmath>
#include <cstdint>
#include <limits>

namespace batchirl {
namespace {

constexpr float kTwoOverPi = 0x1.45f306p-1f;
// -pi/2 split in three for the reduction x - q*pi/2 (the first two parts are exact products).
constexpr float kMinusHalfPiHigh = -0x1.921fb0p+00f;
constexpr float kMinusHalfPiMid = -0x1.5110b4p-22f;
constexpr float kMinusHalfPiLow = -0x1.846988p-48f;
constexpr float kRoundMagic = 0x1.800000p+23f;  // (q + m) - m rounds q to the nearest integer
constexpr float kCosLimit = 71476.0625f;
constexpr float kSinLimit = 117435.992f;

// cos(r) for r in [-pi/4, pi/4], from r^2.
float cos_poly(float r2) {
  float p = std::fma(0x1.98e616p-16f, r2, -0x1.6c06dcp-10f);
  p = std::fma(p, r2, 0x1.55553cp-05f);
  p = std::fma(p, r2, -0x1.000000p-01f);
  return std::fma(p, r2, 0x1.000000p+00f);
}

// sin(r) for r in [-pi/4, pi/4].
float sin_poly(float r, float r2) {
  float p = std::fma(0x1.7d3bbcp-19f, r2, -0x1.a06bbap-13f);
  p = std::fma(p, r2, 0x1.11119ap-07f);
  p = std::fma(p, r2, -0x1.555556p-03f);
  p = std::fma(p, r2, 0.0f);
  return std::fma(p, r, r);
}

// The quadrant offset is 1 for cosine (cos x = sin(x + pi/2)) and 0 for sine.
float sincos(float x, int offset) {
  if (std::isnan(x)) return std::numeric_limits<float>::quiet_NaN();
  if (!(std::fabs(x) <= (offset ? kCosLimit : kSinLimit))) {
    return offset ? std::cos(x) : std::sin(x);  // numpy falls back to libm here
  }
  // numpy writes x*(2/pi), +magic, -magic; GCC (fp-contract=fast) fuses the first two.
  const float q = std::fma(x, kTwoOverPi, kRoundMagic) - kRoundMagic;
  float r = std::fma(q, kMinusHalfPiHigh, x);
  r = std::fma(q, kMinusHalfPiMid, r);
  r = std::fma(q, kMinusHalfPiLow, r);
  const float r2 = r * r;
  const int quadrant = static_cast<int>(q) + offset;
  float result = (quadrant & 1) == 0 ? sin_poly(r, r2) : cos_poly(r2);
  if (quadrant & 2) result = 0.0f - result;
  return result;
}

}  // namespace

float numpy_cos_f32(float x) { return sincos(x, 1); }
float numpy_sin_f32(float x) { return sincos(x, 0); }

}  // namespace batchirl
