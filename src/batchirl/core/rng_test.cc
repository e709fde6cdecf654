#include "batchirl/core/rng.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

// CartPole's reset draws four U(-0.05, 0.05) values in order; resets.csv records them from
// numpy, so these rows pin SeedSequence + PCG64 + Generator.uniform bit for bit.
struct ResetRow {
  std::string seed;
  bool second;
  double state[4];
};

std::vector<ResetRow> cartpole_rows() {
  std::ifstream in(std::string(BATCHIRL_TEST_DATA) + "/gymnasium/resets.csv");
  std::string line;
  std::getline(in, line);
  std::vector<ResetRow> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string env, seed, second, v;
    std::getline(ss, env, ',');
    if (env != "CartPole") continue;
    std::getline(ss, seed, ',');
    std::getline(ss, second, ',');
    ResetRow row{seed, second == "1", {}};
    for (double& x : row.state) {
      std::getline(ss, v, ',');
      x = std::strtod(v.c_str(), nullptr);
    }
    rows.push_back(row);
  }
  return rows;
}

TEST(RngTest, MatchesNumpyPcg64OnEveryRecordedSeed) {
  auto rows = cartpole_rows();
  ASSERT_EQ(rows.size(), 110u);
  for (std::size_t i = 0; i + 1 < rows.size(); i += 2) {
    ASSERT_FALSE(rows[i].second);
    ASSERT_TRUE(rows[i + 1].second);
    Pcg64 rng(SeedSequence::from_decimal(rows[i].seed));
    for (int k = 0; k < 2; ++k) {
      for (double expected : rows[i + k].state) {
        EXPECT_EQ(rng.uniform(-0.05, 0.05), expected) << "seed " << rows[i].seed;
      }
    }
  }
}

TEST(RngTest, Uint64ConstructorEqualsDecimal) {
  Pcg64 a(SeedSequence(uint64_t{9223372036854775813ULL}));
  Pcg64 b(SeedSequence::from_decimal("9223372036854775813"));
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.next64(), b.next64());
}

TEST(RngTest, RejectsNonDecimalSeed) {
  EXPECT_THROW(SeedSequence::from_decimal("12a"), Error);
  EXPECT_THROW(SeedSequence::from_decimal("-1"), Error);
  EXPECT_THROW(SeedSequence::from_decimal(""), Error);
}

TEST(RngTest, BelowIsInRangeAndCoversAllValues) {
  Pcg64 rng(7);
  std::vector<int> counts(5, 0);
  for (int i = 0; i < 5000; ++i) {
    auto v = rng.below(5);
    ASSERT_LT(v, 5u);
    ++counts[v];
  }
  for (int c : counts) EXPECT_NEAR(c, 1000, 150);
}

TEST(RngTest, NormalHasUnitMoments) {
  Pcg64 rng(3);
  double sum = 0, sum2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    double x = rng.normal();
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.03);
  EXPECT_NEAR(sum2 / n, 1.0, 0.05);
}

TEST(RngTest, StateRoundTripContinuesTheStream) {
  Pcg64 a(11);
  a.normal();
  auto saved = a.state();
  Pcg64 b(0);
  b.set_state(saved);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a.normal(), b.normal());
}

}  // namespace
}  // namespace batchirl
