#include "batchirl/env/numpy_float32_trig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace batchirl {
namespace {

// Values printed by numpy 1.24.2 (AVX2/AVX512 + FMA3). sin(1.0f) is 1 ULP above glibc's sinf, the
// case that shows numpy's float32 trig is not libm's.
TEST(NumpyFloat32TrigTest, KnownValues) {
  struct Case {
    float x, cos, sin;
  };
  const Case cases[] = {
      {1.0f, 0x1.14a28p-1f, 0x1.aed54ap-1f},   {-2.0f, -0x1.aa2264p-2f, -0x1.d18f6ep-1f},
      {0.05f, 0x1.ff5c32p-1f, 0x1.996deap-5f}, {-0.1f, 0x1.fd713p-1f, -0x1.98eaeep-4f},
      {3.0f, -0x1.fae04cp-1f, 0x1.210386p-3f}, {1e4f, -0x1.e780e8p-1f, -0x1.38f2fap-2f},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(numpy_cos_f32(c.x), c.cos) << c.x;
    EXPECT_EQ(numpy_sin_f32(c.x), c.sin) << c.x;
  }
  EXPECT_NE(numpy_sin_f32(1.0f), std::sin(1.0f));  // glibc rounds correctly here
  EXPECT_TRUE(std::isnan(numpy_cos_f32(NAN)));
  EXPECT_TRUE(std::isnan(numpy_sin_f32(INFINITY)));
  EXPECT_EQ(numpy_cos_f32(1e6f), std::cos(1e6f));  // beyond Cody-Waite's range: libm
}

// Cross-check on 300k float32 values against the installed numpy, where it has the same SIMD
// path (x86 with AVX2+FMA3); skipped without /usr/bin/python3 + numpy.
TEST(NumpyFloat32TrigTest, MatchesInstalledNumpy) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("batchirl_trig_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string bin = (dir / "trig.bin").string();
  const std::string script =
      "import numpy as np, sys\n"
      "f = np.core._multiarray_umath.__cpu_features__\n"
      "if not (f.get('AVX2') and f.get('FMA3')): sys.exit(3)\n"
      "r = np.random.default_rng(7)\n"
      "x = np.concatenate([r.uniform(-0.1, 0.1, 100000), r.uniform(-4, 4, 100000),\n"
      "                    r.uniform(-1e5, 1e5, 100000)]).astype(np.float32)\n"
      "np.stack([x, np.cos(x), np.sin(x)], 1).astype(np.float32).tofile('" +
      bin + "')\n";
  std::ofstream(dir / "gen.py") << script;
  const int rc =
      std::system(("/usr/bin/python3 " + (dir / "gen.py").string() + " 2>/dev/null").c_str());
  if (rc != 0) {
    std::filesystem::remove_all(dir);
    GTEST_SKIP() << "no /usr/bin/python3 with numpy on an AVX2+FMA3 CPU";
  }
  std::ifstream in(bin, std::ios::binary);
  std::vector<float> v(3);
  int n = 0, bad = 0;
  while (in.read(reinterpret_cast<char*>(v.data()), 3 * sizeof(float))) {
    ++n;
    if (numpy_cos_f32(v[0]) != v[1] || numpy_sin_f32(v[0]) != v[2]) {
      if (++bad <= 5) ADD_FAILURE() << "x = " << v[0];
    }
  }
  std::filesystem::remove_all(dir);
  EXPECT_EQ(n, 300000);
  EXPECT_EQ(bad, 0);
}

}  // namespace
}  // namespace batchirl
