#include "batchirl/data/split.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl {

Split split_episodes(const Dataset& ds, const SplitSettings& settings) {
  const int e = ds.num_episodes();
  require(e > 0, "split: the dataset has no episodes");
  require(settings.train_fraction > 0.0 && settings.train_fraction <= 1.0,
          "split: train_fraction {} must be in (0, 1]", settings.train_fraction);
  Split out;
  if (e == 1) {
    out.train_episodes = out.validation_episodes = {0};
    out.train = ds.subset(out.train_episodes);
    out.validation = out.train;
    out.overlapping = true;
    return out;
  }
  std::vector<int> ids(e);
  std::iota(ids.begin(), ids.end(), 0);
  Pcg64 rng(settings.seed);
  rng.shuffle(ids.begin(), ids.end());
  const int n_train =
      std::clamp(static_cast<int>(std::lround(settings.train_fraction * e)), 1, e - 1);
  out.train_episodes.assign(ids.begin(), ids.begin() + n_train);
  out.validation_episodes.assign(ids.begin() + n_train, ids.end());
  std::sort(out.train_episodes.begin(), out.train_episodes.end());
  std::sort(out.validation_episodes.begin(), out.validation_episodes.end());
  out.train = ds.subset(out.train_episodes);
  out.validation = ds.subset(out.validation_episodes);
  return out;
}

}  // namespace batchirl
