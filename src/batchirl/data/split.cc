#include "batchirl/data/split.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl {
namespace {

std::vector<int> sorted(std::vector<int>::const_iterator begin,
                        std::vector<int>::const_iterator end) {
  std::vector<int> ids(begin, end);
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace

Split split_episodes(const Dataset& ds, const SplitSettings& settings) {
  const int e = ds.num_episodes();
  require(e > 0, "split: the dataset has no episodes");
  require(settings.train_fraction > 0.0 && settings.train_fraction <= 1.0,
          "split: train_fraction {} must be in (0, 1]", settings.train_fraction);
  require(settings.test_fraction >= 0.0 && settings.test_fraction < 1.0,
          "split: test_fraction {} must be in [0, 1)", settings.test_fraction);
  int n_test = 0;
  if (settings.test_fraction > 0.0) {
    require(e >= 3,
            "split: test_fraction {} needs at least 3 episodes (one each for test, train and "
            "validation), the dataset has {}; set test_fraction = 0 to use no test set",
            settings.test_fraction, e);
    n_test = std::clamp(static_cast<int>(std::lround(settings.test_fraction * e)), 1, e - 2);
  }
  Split out;
  std::vector<int> ids(e);
  std::iota(ids.begin(), ids.end(), 0);
  Pcg64 rng(settings.seed);
  rng.shuffle(ids.begin(), ids.end());
  out.test_episodes = sorted(ids.begin(), ids.begin() + n_test);
  out.test = ds.subset(out.test_episodes);
  const int rest = e - n_test;
  if (rest == 1) {
    out.train_episodes = out.validation_episodes = {ids[n_test]};
    out.train = ds.subset(out.train_episodes);
    out.validation = out.train;
    out.overlapping = true;
    return out;
  }
  const int n_train =
      std::clamp(static_cast<int>(std::lround(settings.train_fraction * rest)), 1, rest - 1);
  out.train_episodes = sorted(ids.begin() + n_test, ids.begin() + n_test + n_train);
  out.validation_episodes = sorted(ids.begin() + n_test + n_train, ids.end());
  out.train = ds.subset(out.train_episodes);
  out.validation = ds.subset(out.validation_episodes);
  return out;
}

}  // namespace batchirl
