#include "batchirl/rl/sum_tree.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl::rl {
namespace {

// Linear-scan reference: first leaf whose cumulative sum exceeds mass.
std::size_t brute_find(const std::vector<double>& p, double mass) {
  double acc = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    acc += p[i];
    if (mass < acc) return i;
  }
  return p.size();
}

TEST(SumTree, MatchesBruteForceOnRandomUpdates) {
  Pcg64 rng(7);
  for (std::size_t n : {1u, 2u, 3u, 5u, 8u, 13u, 64u, 100u, 1000u}) {
    SumTree tree(n);
    // Integer priorities keep every partial sum exact, so find() must agree with the scan exactly.
    std::vector<double> p(n, 0.0);
    std::vector<bool> occ(n, false);
    for (int step = 0; step < 3000; ++step) {
      std::size_t i = rng.below(n);
      if (rng.uniform() < 0.15) {
        tree.clear(i);
        p[i] = 0.0;
        occ[i] = false;
      } else {
        p[i] = static_cast<double>(rng.below(1000));
        occ[i] = true;
        tree.set(i, p[i]);
      }
      double total = std::accumulate(p.begin(), p.end(), 0.0);
      ASSERT_EQ(tree.total(), total);
      double mn = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < n; ++k)
        if (occ[k]) mn = std::min(mn, p[k]);
      ASSERT_EQ(tree.min(), mn);
      ASSERT_EQ(tree.get(i), p[i]);
      ASSERT_EQ(tree.occupied(i), occ[i]);
      if (total > 0.0) {
        double mass = static_cast<double>(rng.below(static_cast<uint64_t>(total))) + 0.5;
        ASSERT_EQ(tree.find(mass), brute_find(p, mass)) << "n=" << n << " mass=" << mass;
        ASSERT_EQ(tree.find(0.0), brute_find(p, 0.0));
      }
    }
  }
}

TEST(SumTree, RealPrioritiesTotalsAndBoundaries) {
  Pcg64 rng(11);
  const std::size_t n = 777;
  SumTree tree(n);
  std::vector<double> p(n);
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = rng.uniform() * 10.0;
    tree.set(i, p[i]);
  }
  double total = std::accumulate(p.begin(), p.end(), 0.0);
  EXPECT_NEAR(tree.total(), total, 1e-10 * total);
  EXPECT_EQ(tree.min(), *std::min_element(p.begin(), p.end()));
  // Out-of-range masses clamp to a positive leaf instead of running off the end.
  tree.clear(n - 1);
  tree.set(0, 0.0);
  std::size_t hi = tree.find(tree.total() * 2.0);
  std::size_t lo = tree.find(-1.0);
  EXPECT_LT(hi, n - 1);
  EXPECT_GT(tree.get(hi), 0.0);
  EXPECT_EQ(lo, 1u);
}

TEST(SumTree, NeverFindsZeroLeaves) {
  SumTree tree(10);
  tree.set(3, 0.0);
  tree.set(4, 2.0);
  tree.set(7, 0.0);
  tree.set(9, 1.0);
  Pcg64 rng(3);
  for (int k = 0; k < 10000; ++k) {
    std::size_t i = tree.find(rng.uniform() * tree.total());
    ASSERT_TRUE(i == 4 || i == 9) << i;
  }
  EXPECT_EQ(tree.find(2.0), 9u);
  EXPECT_EQ(tree.find(1.999), 4u);
  EXPECT_EQ(tree.min(), 0.0);  // occupied zero leaves count for min
}

TEST(SumTree, AssignRebuildsInLinearTime) {
  SumTree tree(6);
  tree.set(5, 9.0);
  std::vector<double> p = {1.0, 2.0, 3.0, 4.0};
  tree.assign(p);
  EXPECT_EQ(tree.total(), 10.0);
  EXPECT_EQ(tree.min(), 1.0);
  EXPECT_FALSE(tree.occupied(5));
  EXPECT_EQ(tree.get(5), 0.0);
  EXPECT_EQ(tree.find(3.5), 2u);
}

TEST(SumTree, BadArgumentsThrow) {
  EXPECT_THROW(SumTree(0), Error);
  SumTree tree(4);
  EXPECT_THROW(tree.find(0.5), Error);  // empty
  EXPECT_THROW(tree.set(4, 1.0), Error);
  EXPECT_THROW(tree.set(0, std::nan("")), Error);
  EXPECT_THROW(tree.set(0, -1.0), Error);
  EXPECT_THROW(tree.set(0, std::numeric_limits<double>::infinity()), Error);
  EXPECT_THROW(tree.get(4), Error);
  EXPECT_THROW(tree.clear(9), Error);
  std::vector<double> too_many(5, 1.0);
  EXPECT_THROW(tree.assign(too_many), Error);
  std::vector<double> bad = {1.0, std::nan("")};
  EXPECT_THROW(tree.assign(bad), Error);
  tree.set(1, 1.0);
  EXPECT_THROW(tree.find(std::nan("")), Error);
}

}  // namespace
}  // namespace batchirl::rl
