#include "batchirl/il/mmd_reward.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "batchirl/core/error.h"

namespace batchirl::il {
namespace {

RowMatrixD random_matrix(Eigen::Index n, Eigen::Index d, uint64_t seed, double shift = 0) {
  Pcg64 rng(seed);
  RowMatrixD x(n, d);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.normal() + shift;
  return x;
}

double brute_kernel(const RowMatrixD& x, Eigen::Index i, const RowMatrixD& y, Eigen::Index j,
                    const std::vector<double>& sigmas) {
  const double s = (x.row(i) - y.row(j)).squaredNorm();
  double k = 0;
  for (double sg : sigmas) k += std::exp(-sg * s);
  return k / static_cast<double>(sigmas.size());
}

double brute_mean(const RowMatrixD& x, const RowMatrixD& y, const std::vector<double>& sigmas) {
  double acc = 0;
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (Eigen::Index j = 0; j < y.rows(); ++j) acc += brute_kernel(x, i, y, j, sigmas);
  return acc / static_cast<double>(x.rows() * y.rows());
}

// A discrete expert dataset: one episode of n steps, obs 2-d, actions cycling over 3.
Dataset discrete_expert(int n, uint64_t seed) {
  Dataset d;
  d.num_actions = 3;
  Episode e;
  Pcg64 rng(seed);
  e.observations.resize(n, 2);
  for (Eigen::Index i = 0; i < e.observations.size(); ++i)
    e.observations.data()[i] = static_cast<float>(rng.normal());
  e.next_observations = e.observations;
  for (int t = 0; t < n; ++t) e.actions.push_back(t % 3);
  e.rewards.assign(n, 0.0);
  e.terminated = true;
  d.append_episode(e);
  return d;
}

TEST(MmdFeatures, DiscreteLayoutIsTheObsBlockOfTheTakenActionPlusOne) {
  RowMatrixF expert(2, 2);
  expert << 0, 10, 2, 30;  // mean (1, 20), std (1, 10)
  ActionBatch ea;
  ea.indices = {0, 2};
  const MmdFeatures feat(expert, ea, ActionSpace::discrete(3));
  EXPECT_EQ(feat.dim(), 3 * 4 + 1);
  RowMatrixF obs(1, 2);
  obs << 3, 0;  // z = (2, −2)
  ActionBatch a;
  a.indices = {1};
  const RowMatrixD f = feat(obs, a);
  ASSERT_EQ(f.cols(), 13);
  RowMatrixD want = RowMatrixD::Zero(1, 13);
  want(0, 4) = 2;
  want(0, 5) = -2;
  want(0, 6) = 0.0004;  // (0.01·2)²
  want(0, 7) = 0.0004;
  want(0, 12) = 1;
  EXPECT_LT((f - want).cwiseAbs().maxCoeff(), 1e-12) << f;
}

TEST(MmdFeatures, BoxLayoutIsStandardisedObsAndActionPlusOne) {
  RowMatrixF expert(2, 1);
  expert << -1, 1;
  ActionBatch ea;
  ea.kind = ActionKind::kContinuous;
  ea.values.resize(2, 2);
  ea.values << 0, 5, 4, 5;  // action mean (2, 5), std (2, constant → 1)
  const MmdFeatures feat(expert, ea, ActionSpace::box(2, -10, 10));
  EXPECT_EQ(feat.dim(), 4);
  RowMatrixF obs(1, 1);
  obs << 3;
  ActionBatch a;
  a.kind = ActionKind::kContinuous;
  a.values.resize(1, 2);
  a.values << 6, 7;
  const RowMatrixD f = feat(obs, a);
  EXPECT_DOUBLE_EQ(f(0, 0), 3);
  EXPECT_DOUBLE_EQ(f(0, 1), 2);
  EXPECT_DOUBLE_EQ(f(0, 2), 2);
  EXPECT_DOUBLE_EQ(f(0, 3), 1);
}

TEST(MmdKernel, BlockedDistancesAndRowMeansMatchBruteForce) {
  const RowMatrixD x = random_matrix(11, 5, 1), y = random_matrix(7, 5, 2, 0.5);
  const RowMatrixD s = squared_distances(x, y, 3);  // 3 does not divide 11 or 7
  for (Eigen::Index i = 0; i < 11; ++i)
    for (Eigen::Index j = 0; j < 7; ++j)
      EXPECT_NEAR(s(i, j), (x.row(i) - y.row(j)).squaredNorm(), 1e-10);
  const std::vector<double> sigmas{0.3, 2.0};
  const Eigen::VectorXd m = kernel_row_means(x, y, sigmas, 4);
  for (Eigen::Index i = 0; i < 11; ++i) {
    double want = 0;
    for (Eigen::Index j = 0; j < 7; ++j) want += brute_kernel(x, i, y, j, sigmas);
    EXPECT_NEAR(m[i], want / 7, 1e-12) << i;
  }
}

// The grouped forms give the dense forms' numbers on the features they stand for: discrete
// rows (4 actions, one of them never taken by y) to rounding, Box rows exactly.
TEST(MmdKernel, GroupedFormsEqualTheDenseOnes) {
  RowMatrixF expert_obs(6, 3);
  Pcg64 rng(41);
  for (Eigen::Index i = 0; i < expert_obs.size(); ++i)
    expert_obs.data()[i] = static_cast<float>(rng.normal());
  ActionBatch ea;
  ea.indices = {0, 1, 2, 3, 0, 1};
  const MmdFeatures feat(expert_obs, ea, ActionSpace::discrete(4));
  auto sample = [&](Eigen::Index n, int actions, uint64_t seed) {
    Pcg64 r(seed);
    RowMatrixF obs(n, 3);
    for (Eigen::Index i = 0; i < obs.size(); ++i)
      obs.data()[i] = static_cast<float>(r.normal() * 0.5 + 0.2);
    ActionBatch a;
    for (Eigen::Index i = 0; i < n; ++i)
      a.indices.push_back(static_cast<int32_t>(r.below(actions)));
    return std::make_pair(obs, a);
  };
  const auto [ox, ax] = sample(37, 4, 1);
  const auto [oy, ay] = sample(23, 3, 2);  // action 3 absent
  const double D = feat.dim();
  const RowMatrixD dx = feat(ox, ax) / D, dy = feat(oy, ay) / D;
  const GroupedFeatures gx = feat.grouped(ox, ax), gy = feat.grouped(oy, ay);
  EXPECT_EQ(gx.groups, 4);
  EXPECT_EQ(gx.u.cols(), 6);
  const RowMatrixD sd = squared_distances(dx, dy, 5), sg = squared_distances(gx, gy, 5);
  ASSERT_EQ(sg.rows(), 37);
  ASSERT_EQ(sg.cols(), 23);
  EXPECT_LT((sd - sg).cwiseAbs().maxCoeff(), 1e-15 * (1 + sd.cwiseAbs().maxCoeff()));
  const std::vector<double> sigmas{0.5 * D * D, 0.02 * D * D};
  for (const auto& [x, y, gxx, gyy] :
       {std::tuple{&dx, &dy, &gx, &gy}, std::tuple{&dx, &dx, &gx, &gx}}) {
    const Eigen::VectorXd kd = kernel_row_means(*x, *y, sigmas, 7);
    const Eigen::VectorXd kg = kernel_row_means(*gxx, *gyy, sigmas, 7);
    ASSERT_EQ(kg.size(), kd.size());
    for (Eigen::Index i = 0; i < kd.size(); ++i) EXPECT_NEAR(kg[i], kd[i], 1e-13) << i;
    EXPECT_GT(kd.maxCoeff() - kd.minCoeff(), 1e-3);  // the kernels are not all alike
  }
  Pcg64 r1(5), r2(5);
  EXPECT_NEAR(median_bandwidth(gx, gy, 10, r1), median_bandwidth(dx, dy, 10, r2),
              1e-12 * median_bandwidth(dx, dy, 1000, r1));
  // Box rows: one group, the dense computation itself.
  RowMatrixF box_obs = expert_obs;
  ActionBatch box;
  box.kind = ActionKind::kContinuous;
  box.values = RowMatrixF::Constant(6, 2, 0.3f);
  box.values(1, 0) = -0.4f;
  const MmdFeatures bfeat(box_obs, box, ActionSpace::box({-1, -1}, {1, 1}));
  const GroupedFeatures gb = bfeat.grouped(box_obs, box);
  EXPECT_EQ(gb.groups, 1);
  const RowMatrixD db = bfeat(box_obs, box) / static_cast<double>(bfeat.dim());
  EXPECT_EQ(gb.u, db);
  EXPECT_EQ(kernel_row_means(gb, gb, sigmas), kernel_row_means(db, db, sigmas));
  GroupedFeatures wrong = gy;
  wrong.groups = 3;
  EXPECT_THROW(kernel_row_means(gx, wrong, sigmas), Error);
}

TEST(MmdKernel, Mmd2IsZeroForIdenticalSamplesAndGrowsWithAShift) {
  const std::vector<double> sigmas{0.5, 0.1};
  const RowMatrixD x = random_matrix(300, 3, 3);
  EXPECT_NEAR(mmd2_biased(x, x, sigmas, 64), 0.0, 1e-12);
  const double small = mmd2_biased(x, random_matrix(300, 3, 4, 0.5), sigmas, 64);
  const double large = mmd2_biased(x, random_matrix(300, 3, 4, 2.0), sigmas, 64);
  // Another sample of the same law: small but positive (the biased estimate is ≥ 0).
  const double same = mmd2_biased(x, random_matrix(300, 3, 4), sigmas, 64);
  EXPECT_GT(same, 0);
  EXPECT_GT(small, 3 * same);
  EXPECT_GT(large, 3 * small);
  // And equal to the brute-force V-statistic.
  const RowMatrixD y = random_matrix(40, 3, 5, 1.0), xs = x.topRows(30);
  EXPECT_NEAR(mmd2_biased(xs, y, sigmas, 7),
              brute_mean(xs, xs, sigmas) - 2 * brute_mean(xs, y, sigmas) + brute_mean(y, y, sigmas),
              1e-12);
}

TEST(MmdKernel, MedianHeuristicByHand) {
  Pcg64 rng(0);
  RowMatrixD x(3, 1), y(1, 1), x4(4, 1);
  x << 0, 1, 3;
  y << 0;
  EXPECT_DOUBLE_EQ(median_bandwidth(x, y, 100, rng), 1.0);  // {0, 1, 9}
  x4 << 0, 1, 3, 4;
  EXPECT_DOUBLE_EQ(median_bandwidth(x4, y, 100, rng), 0.2);  // {0, 1, 9, 16} → 5
  // Self-pairs (zeros) count, as np.median of the whole matrix: {0,1,9, 1,0,4, 9,4,0} → 1.
  EXPECT_DOUBLE_EQ(median_bandwidth(x, x, 100, rng), 1.0);
  EXPECT_THROW(median_bandwidth(y, y, 100, rng), Error);
}

TEST(MmdReward, SquashingSignsAndRanges) {
  std::vector<double> r{-1.0, 0.5, 2.0};
  squash_rewards(r, false, true, 1e-4);
  // Default: ≥ 0, 0 at rmin, monotone, −log(m/range) at rmax.
  EXPECT_NEAR(r[0], 0.0, 1e-15);
  EXPECT_GT(r[1], 0);
  EXPECT_GT(r[2], r[1]);
  EXPECT_NEAR(r[2], -std::log(3e-4 / (3 + 3e-4)), 1e-12);
  std::vector<double> z{-1.0, 0.5, 2.0};
  squash_rewards(z, true, true, 1e-4);
  // Favour zero: ≤ 0, 0 at rmax, log(m/range) at rmin.
  EXPECT_NEAR(z[2], 0.0, 1e-15);
  EXPECT_LT(z[1], 0);
  EXPECT_LT(z[0], z[1]);
  EXPECT_NEAR(z[0], std::log(3e-4 / (3 + 3e-4)), 1e-12);
  // rmax = max(0, max r): all-negative rewards keep 0 as the top of the range.
  std::vector<double> neg{-2.0, -1.0};
  squash_rewards(neg, false, true, 1e-4);
  EXPECT_NEAR(neg[1], -std::log((1 + 2e-4) / (2 + 2e-4)), 1e-12);
  std::vector<double> flat{0.0, 0.0};
  squash_rewards(flat, false, true, 1e-4);
  EXPECT_EQ(flat, (std::vector<double>{0.0, 0.0}));
  std::vector<double> lin{-1.0, 2.0};
  squash_rewards(lin, false, false, 1e-4);
  EXPECT_EQ(lin, (std::vector<double>{0.0, 3.0}));
}

// The hook's rewards are the squashed, normalised witness computed by brute force on the
// features, with σ_E = 1/median of the expert's own distances and σ_π from the batch.
TEST(MmdReward, WitnessMatchesBruteForce) {
  const Dataset expert = discrete_expert(30, 7);
  MmdRewardSettings st;
  st.data_subsample = 1;
  MmdReward reward(expert, ActionSpace::discrete(3), st);
  EXPECT_EQ(reward.expert_points(), 30);
  RowMatrixF obs(20, 2);
  Pcg64 rng(8);
  for (Eigen::Index i = 0; i < obs.size(); ++i)
    obs.data()[i] = static_cast<float>(rng.normal() + 0.7);
  ActionBatch acts;
  for (int i = 0; i < 20; ++i) acts.indices.push_back(static_cast<int32_t>(rng.below(3)));
  std::vector<double> r;
  reward(obs, acts, r);
  ASSERT_EQ(r.size(), 20u);

  const MmdFeatures& feat = reward.features();
  const double D = feat.dim();
  ActionBatch ea;
  ea.indices = expert.actions;
  const RowMatrixD fe = feat(expert.observations, ea) / D, fp = feat(obs, acts) / D;
  // σ_E by hand: the median of all 900 expert–expert squared distances.
  std::vector<double> dists;
  for (Eigen::Index i = 0; i < 30; ++i)
    for (Eigen::Index j = 0; j < 30; ++j) dists.push_back((fe.row(i) - fe.row(j)).squaredNorm());
  std::sort(dists.begin(), dists.end());
  EXPECT_NEAR(reward.sigmas()[1], 1.0 / (0.5 * (dists[449] + dists[450])), 1e-9);
  // 20 policy points < 30 expert points: σ_π uses all of them.
  std::vector<double> pd;
  for (Eigen::Index i = 0; i < 20; ++i)
    for (Eigen::Index j = 0; j < 30; ++j) pd.push_back((fp.row(i) - fe.row(j)).squaredNorm());
  std::sort(pd.begin(), pd.end());
  EXPECT_NEAR(reward.sigmas()[0], 1.0 / (0.5 * (pd[299] + pd[300])), 1e-9);

  const std::vector<double>& sg = reward.sigmas();
  const double mmd2 = brute_mean(fp, fp, sg) - 2 * brute_mean(fp, fe, sg) + brute_mean(fe, fe, sg);
  EXPECT_NEAR(reward.mmd2(), mmd2, 1e-12);
  EXPECT_GT(mmd2, 0);
  std::vector<double> want(20);
  for (Eigen::Index i = 0; i < 20; ++i) {
    double kp = 0, ke = 0;
    for (Eigen::Index j = 0; j < 20; ++j) kp += brute_kernel(fp, i, fp, j, sg);
    for (Eigen::Index j = 0; j < 30; ++j) ke += brute_kernel(fp, i, fe, j, sg);
    want[i] = -(kp / 20 - ke / 30) / std::sqrt(mmd2);
  }
  squash_rewards(want, false, true, 1e-4);
  for (int i = 0; i < 20; ++i) EXPECT_NEAR(r[i], want[i], 1e-9) << i;
}

// Expert-like pairs earn more than far-off ones; σ_π is refreshed on schedule only.
TEST(MmdReward, ExpertLikePointsEarnMoreAndBandwidthRefreshesOnSchedule) {
  const Dataset expert = discrete_expert(60, 9);
  MmdRewardSettings st;
  st.data_subsample = 1;
  st.bandwidth_refresh = 2;
  MmdReward reward(expert, ActionSpace::discrete(3), st);
  RowMatrixF obs(40, 2);
  ActionBatch acts;
  for (int i = 0; i < 40; ++i) {
    // Half copies of expert pairs, half far away with a wrong action.
    if (i < 20) {
      obs.row(i) = expert.observations.row(i);
      acts.indices.push_back(expert.actions[i]);
    } else {
      obs.row(i).setConstant(8.0f + 0.1f * static_cast<float>(i));
      acts.indices.push_back(0);
    }
  }
  std::vector<double> r;
  reward(obs, acts, r);
  const double s0 = reward.sigmas()[0];
  double near = 0, far = 0;
  for (int i = 0; i < 20; ++i) near += r[i];
  for (int i = 20; i < 40; ++i) far += r[i];
  EXPECT_GT(near, 2 * far);
  for (double v : r) EXPECT_GE(v, 0);
  RowMatrixF shifted = obs.array() + 3.0f;
  reward(shifted, acts, r);
  EXPECT_EQ(reward.sigmas()[0], s0);  // call 1: kept
  reward(shifted, acts, r);
  EXPECT_NE(reward.sigmas()[0], s0);  // call 2: refreshed
  EXPECT_EQ(reward.calls(), 3);
}

TEST(MmdReward, SubsamplingKeepsEveryKthStepAndRejectsMismatchedData) {
  const Dataset expert = discrete_expert(50, 1);
  MmdRewardSettings st;
  st.data_subsample = 10;
  MmdReward reward(expert, ActionSpace::discrete(3), st);
  EXPECT_EQ(reward.expert_points(), 5);
  EXPECT_THROW(MmdReward(expert, ActionSpace::discrete(4), st), Error);
  st.data_subsample = 0;
  EXPECT_THROW(MmdReward(expert, ActionSpace::discrete(3), st), Error);
}

}  // namespace
}  // namespace batchirl::il
