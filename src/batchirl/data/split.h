// Train/validation split by whole episodes (transitions of one episode never straddle the two
// sets, so validation measures generalisation to unseen trajectories). Seeded and reproducible.
#pragma once

#include <cstdint>
#include <vector>

#include "batchirl/data/dataset.h"

namespace batchirl {

struct SplitSettings {
  double train_fraction = 0.7;  // share of episodes for training (thesis: 70/30)
  uint64_t seed = 0;
};

struct Split {
  Dataset train, validation;
  std::vector<int> train_episodes, validation_episodes;  // ids in the source, ascending
  // True only for a one-episode dataset: the single episode is both train and validation
  // (the least surprising choice: no learner sees an empty set, and the overlap is flagged).
  bool overlapping = false;
};

// Shuffles episode ids with Pcg64(seed), puts the first round(train_fraction * E) ids, clamped
// to [1, E-1], in train and the rest in validation; each side keeps the source's order.
// Throws Error for an empty dataset or a train_fraction outside (0, 1].
Split split_episodes(const Dataset& dataset, const SplitSettings& settings = {});

}  // namespace batchirl
