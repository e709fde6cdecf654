// Train/validation/test split by whole episodes (transitions of one episode never straddle two
// sets, so validation and test measure generalisation to unseen trajectories). Seeded and
// reproducible.
//
// The test set is empty by default: the grids and `batchirl eval --demos` test on separately
// recorded held-out expert episodes, so the thesis's 70/30 train/validation split of the
// demonstrations is unchanged. A user with a single dataset sets test_fraction to hold episodes
// out of it; the pipeline (exp/irl_pipeline.h) then never lets the method see them.
#pragma once

#include <cstdint>
#include <vector>

#include "batchirl/data/dataset.h"

namespace batchirl {

struct SplitSettings {
  double train_fraction = 0.7;  // share of the non-test episodes for training (thesis: 70/30)
  uint64_t seed = 0;
  double test_fraction = 0.0;  // share of all episodes held out as the test set, in [0, 1)
};

struct Split {
  Dataset train, validation, test;
  // Ids in the source, ascending; the three sets are disjoint (but for `overlapping`) and
  // together hold every episode.
  std::vector<int> train_episodes, validation_episodes, test_episodes;
  // True only when one episode remains for train and validation (a one-episode dataset with no
  // test set): it is then both (no learner sees an empty set, and the overlap is flagged).
  bool overlapping = false;
};

// Shuffles the episode ids with Pcg64(seed). With test_fraction > 0 the first
// n_test = round(test_fraction * E) ids, clamped to [1, E - 2], are the test set: a requested
// test set is never empty and leaves at least one episode each for train and validation, so it
// needs E ≥ 3 (an Error otherwise, rather than a test set overlapping training). Of the R
// remaining ids the next round(train_fraction * R), clamped to [1, R - 1], are train and the rest
// validation (R = 1 only without a test set: see `overlapping`). Each set keeps the source's
// order. With test_fraction = 0 the split is the train/validation split of earlier versions.
// Throws Error for an empty dataset, a train_fraction outside (0, 1] or a test_fraction outside
// [0, 1).
Split split_episodes(const Dataset& dataset, const SplitSettings& settings = {});

}  // namespace batchirl
