#include "batchirl/data/split.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <numeric>
#include <set>
#include <string>
#include <utility>

#include "batchirl/core/error.h"
#include "batchirl/data/normalizer.h"
#include "batchirl/data/test_util.h"
#include "batchirl/data/validation.h"

namespace batchirl {
namespace {

void expect_error_naming(const std::function<void()>& f, const std::string& text) {
  try {
    f();
    ADD_FAILURE() << "no error for " << text;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(DataSplit, WholeEpisodesSeededAndReproducible) {
  const Dataset ds = testing::toy_dataset(ActionKind::kDiscrete, 10);
  const Split a = split_episodes(ds, {.train_fraction = 0.7, .seed = 5});
  const Split b = split_episodes(ds, {.train_fraction = 0.7, .seed = 5});
  EXPECT_EQ(a.train_episodes, b.train_episodes);
  EXPECT_EQ(a.train_episodes.size(), 7u);
  EXPECT_EQ(a.validation_episodes.size(), 3u);
  EXPECT_FALSE(a.overlapping);
  // Disjoint, covering, ascending.
  std::set<int> all(a.train_episodes.begin(), a.train_episodes.end());
  all.insert(a.validation_episodes.begin(), a.validation_episodes.end());
  EXPECT_EQ(all.size(), 10u);
  EXPECT_TRUE(std::is_sorted(a.train_episodes.begin(), a.train_episodes.end()));
  // Each side holds exactly its episodes, whole.
  int64_t n = 0;
  for (std::size_t k = 0; k < a.validation_episodes.size(); ++k) {
    const Episode got = a.validation.episode(static_cast<int>(k));
    const Episode want = ds.episode(a.validation_episodes[k]);
    EXPECT_TRUE(got.observations == want.observations);
    EXPECT_EQ(got.rewards, want.rewards);
    n += ds.episode_length(a.validation_episodes[k]);
  }
  EXPECT_EQ(a.validation.num_transitions(), n);
  EXPECT_EQ(a.train.num_transitions() + a.validation.num_transitions(), ds.num_transitions());
  EXPECT_NO_THROW(validate(a.train, "train"));
  EXPECT_NO_THROW(validate(a.validation, "validation"));
  // The seed matters: some seed in 1..5 gives a different split.
  bool differs = false;
  for (uint64_t s = 1; s <= 5; ++s)
    differs |= split_episodes(ds, {.seed = s}).train_episodes != a.train_episodes;
  EXPECT_TRUE(differs);
}

TEST(DataSplit, EdgeCases) {
  const Dataset two = testing::toy_dataset(ActionKind::kDiscrete, 2);
  EXPECT_EQ(split_episodes(two, {.train_fraction = 0.99}).train_episodes.size(),
            1u);  // >= 1 validation
  EXPECT_EQ(split_episodes(two, {.train_fraction = 0.01}).train_episodes.size(), 1u);  // >= 1 train
  const Dataset one = testing::toy_dataset(ActionKind::kDiscrete, 1);
  const Split s = split_episodes(one);
  EXPECT_TRUE(s.overlapping);
  EXPECT_EQ(s.train_episodes, std::vector<int>{0});
  EXPECT_EQ(s.validation_episodes, std::vector<int>{0});
  testing::expect_same_dataset(s.validation, one);
  EXPECT_THROW(split_episodes(Dataset{}), Error);
  EXPECT_THROW(split_episodes(two, {.train_fraction = 0.0}), Error);
  EXPECT_THROW(split_episodes(two, {.train_fraction = 1.5}), Error);
}

// Every id in exactly one of the three sets (ascending), each set holding its episodes whole.
void expect_partition(const Dataset& ds, const Split& s) {
  std::vector<int> all;
  for (const auto* ids : {&s.train_episodes, &s.validation_episodes, &s.test_episodes}) {
    EXPECT_TRUE(std::is_sorted(ids->begin(), ids->end()));
    all.insert(all.end(), ids->begin(), ids->end());
  }
  std::sort(all.begin(), all.end());
  std::vector<int> want(ds.num_episodes());
  std::iota(want.begin(), want.end(), 0);
  EXPECT_EQ(all, want);  // disjoint and covering
  const std::pair<const Dataset*, const std::vector<int>*> sets[] = {
      {&s.train, &s.train_episodes},
      {&s.validation, &s.validation_episodes},
      {&s.test, &s.test_episodes}};
  for (const auto& [set, ids] : sets) {
    ASSERT_EQ(set->num_episodes(), static_cast<int>(ids->size()));
    for (std::size_t k = 0; k < ids->size(); ++k) {
      EXPECT_EQ(set->episode(static_cast<int>(k)).rewards, ds.episode((*ids)[k]).rewards);
    }
  }
  EXPECT_EQ(s.train.num_transitions() + s.validation.num_transitions() + s.test.num_transitions(),
            ds.num_transitions());
}

TEST(DataSplit, TestSetDisjointSeededAndReproducible) {
  const Dataset ds = testing::toy_dataset(ActionKind::kDiscrete, 20);
  const SplitSettings settings{.train_fraction = 0.7, .seed = 3, .test_fraction = 0.25};
  const Split a = split_episodes(ds, settings);
  EXPECT_EQ(a.test_episodes.size(), 5u);        // round(0.25 * 20)
  EXPECT_EQ(a.train_episodes.size(), 11u);      // round(0.7 * 15)
  EXPECT_EQ(a.validation_episodes.size(), 4u);  // the rest
  EXPECT_FALSE(a.overlapping);
  expect_partition(ds, a);
  EXPECT_NO_THROW(validate(a.test, "test"));
  const Split b = split_episodes(ds, settings);
  EXPECT_EQ(a.test_episodes, b.test_episodes);
  EXPECT_EQ(a.train_episodes, b.train_episodes);
  EXPECT_EQ(a.validation_episodes, b.validation_episodes);
  bool differs = false;
  for (uint64_t s = 4; s <= 8; ++s) {
    SplitSettings other = settings;
    other.seed = s;
    const Split c = split_episodes(ds, other);
    expect_partition(ds, c);
    differs |= c.test_episodes != a.test_episodes;
  }
  EXPECT_TRUE(differs);
  // No test set: exactly the train/validation split of test_fraction = 0 as before (the test
  // ids come first in the shuffle, so taking none leaves the rest where it was).
  const Split none = split_episodes(ds, {.train_fraction = 0.7, .seed = 3});
  EXPECT_TRUE(none.test_episodes.empty());
  EXPECT_EQ(none.test.num_transitions(), 0);
  EXPECT_EQ(none.train_episodes.size(), 14u);
  expect_partition(ds, none);
}

TEST(DataSplit, TestFractionEdgeCases) {
  const Dataset three = testing::toy_dataset(ActionKind::kDiscrete, 3);
  const Dataset ten = testing::toy_dataset(ActionKind::kDiscrete, 10);
  // A requested test set holds at least one episode, and leaves one each for train and
  // validation.
  const Split tiny = split_episodes(ten, {.test_fraction = 0.01});
  EXPECT_EQ(tiny.test_episodes.size(), 1u);
  const Split big = split_episodes(ten, {.test_fraction = 0.99});
  EXPECT_EQ(big.test_episodes.size(), 8u);
  EXPECT_EQ(big.train_episodes.size(), 1u);
  EXPECT_EQ(big.validation_episodes.size(), 1u);
  expect_partition(ten, big);
  const Split min = split_episodes(three, {.test_fraction = 0.5});
  EXPECT_EQ(min.test_episodes.size(), 1u);
  EXPECT_FALSE(min.overlapping);
  expect_partition(three, min);
  // Too few episodes for a test set: an error, never a test set that overlaps training.
  const Dataset two = testing::toy_dataset(ActionKind::kDiscrete, 2);
  const Dataset one = testing::toy_dataset(ActionKind::kDiscrete, 1);
  expect_error_naming([&] { split_episodes(two, {.test_fraction = 0.3}); }, "test_fraction");
  expect_error_naming([&] { split_episodes(one, {.test_fraction = 0.3}); }, "at least 3");
  expect_error_naming([&] { split_episodes(ten, {.test_fraction = 1.0}); }, "test_fraction");
  expect_error_naming([&] { split_episodes(ten, {.test_fraction = -0.1}); }, "test_fraction");
}

TEST(DataNormalizer, FitsMeanAndPopulationStd) {
  Dataset ds;
  ds.num_actions = 1;
  Episode ep;
  ep.observations.resize(4, 3);
  ep.observations << 1, 10, 5, 2, 20, 5, 3, 30, 5, 4, 40, 5;  // column 2 constant
  ep.next_observations = ep.observations;
  ep.actions = {0, 0, 0, 0};
  ep.rewards = {0, 0, 0, 0};
  ds.append_episode(ep);
  const Normalizer n = Normalizer::fit(ds);
  EXPECT_EQ(n.mean, (std::vector<double>{2.5, 25, 5}));
  EXPECT_DOUBLE_EQ(n.std[0], std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(n.std[1], std::sqrt(125.0));
  EXPECT_EQ(n.std[2], 1.0);  // below the floor
  RowMatrixF x = ds.observations;
  n.apply(x);
  EXPECT_NEAR(x.col(0).cast<double>().mean(), 0.0, 1e-7);
  EXPECT_NEAR(std::sqrt(x.col(1).cast<double>().array().square().mean()), 1.0, 1e-6);
  EXPECT_FLOAT_EQ(x(0, 0), static_cast<float>(-1.5 / std::sqrt(1.25)));
  EXPECT_EQ(x(3, 2), 0.0f);
  n.unapply(x);
  EXPECT_TRUE(x.isApprox(ds.observations, 1e-6f));
  Dataset copy = ds;
  n.apply(copy);
  EXPECT_TRUE(copy.observations == copy.next_observations);
  EXPECT_FLOAT_EQ(copy.observations(3, 0), static_cast<float>(1.5 / std::sqrt(1.25)));
  RowMatrixF wrong(2, 2);
  EXPECT_THROW(n.apply(wrong), Error);
  EXPECT_THROW(Normalizer::fit(Dataset{}), Error);
  const Normalizer id = Normalizer::identity(3);
  RowMatrixF y = ds.observations;
  id.apply(y);
  EXPECT_TRUE(y == ds.observations);
}

}  // namespace
}  // namespace batchirl
