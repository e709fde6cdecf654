#include "batchirl/rl/sum_tree.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "batchirl/core/error.h"

namespace batchirl::rl {
namespace {
constexpr double kEmpty = std::numeric_limits<double>::infinity();
}

SumTree::SumTree(std::size_t capacity) : capacity_(capacity) {
  require(capacity >= 1, "sum tree: capacity must be at least 1 (got 0)");
  require(capacity <= (std::size_t{1} << 40), "sum tree: capacity {} is too large", capacity);
  leaves_ = std::bit_ceil(capacity);
  sum_.assign(2 * leaves_, 0.0);
  min_.assign(2 * leaves_, kEmpty);
}

void SumTree::refresh_up(std::size_t node) {
  // Recompute each parent from its children (rather than adding a delta) so rounding cannot drift.
  for (node >>= 1; node >= 1; node >>= 1) {
    sum_[node] = sum_[2 * node] + sum_[2 * node + 1];
    min_[node] = std::min(min_[2 * node], min_[2 * node + 1]);
  }
}

void SumTree::set(std::size_t i, double priority) {
  require(i < capacity_, "sum tree: index {} out of range [0, {})", i, capacity_);
  require(std::isfinite(priority) && priority >= 0.0,
          "sum tree: priority at index {} must be finite and >= 0 (got {})", i, priority);
  std::size_t node = leaves_ + i;
  sum_[node] = priority;
  min_[node] = priority;
  refresh_up(node);
}

void SumTree::clear(std::size_t i) {
  require(i < capacity_, "sum tree: index {} out of range [0, {})", i, capacity_);
  std::size_t node = leaves_ + i;
  sum_[node] = 0.0;
  min_[node] = kEmpty;
  refresh_up(node);
}

void SumTree::assign(std::span<const double> priorities) {
  require(priorities.size() <= capacity_, "sum tree: {} priorities exceed capacity {}",
          priorities.size(), capacity_);
  for (std::size_t i = 0; i < priorities.size(); ++i) {
    double p = priorities[i];
    require(std::isfinite(p) && p >= 0.0,
            "sum tree: priority at index {} must be finite and >= 0 (got {})", i, p);
  }
  std::fill(sum_.begin(), sum_.end(), 0.0);
  std::fill(min_.begin(), min_.end(), kEmpty);
  std::copy(priorities.begin(), priorities.end(), sum_.begin() + leaves_);
  std::copy(priorities.begin(), priorities.end(), min_.begin() + leaves_);
  for (std::size_t node = leaves_ - 1; node >= 1; --node) {
    sum_[node] = sum_[2 * node] + sum_[2 * node + 1];
    min_[node] = std::min(min_[2 * node], min_[2 * node + 1]);
  }
}

double SumTree::get(std::size_t i) const {
  require(i < capacity_, "sum tree: index {} out of range [0, {})", i, capacity_);
  return sum_[leaves_ + i];
}

bool SumTree::occupied(std::size_t i) const {
  require(i < capacity_, "sum tree: index {} out of range [0, {})", i, capacity_);
  return min_[leaves_ + i] != kEmpty;
}

std::size_t SumTree::find(double mass) const {
  require(total() > 0.0, "sum tree: cannot search an empty tree (total priority is 0)");
  require(!std::isnan(mass), "sum tree: search mass is NaN");
  std::size_t node = 1;
  while (node < leaves_) {
    double left = sum_[2 * node];
    double right = sum_[2 * node + 1];
    // Go left when the mass falls there, or when rounding pushed it past a right side of zero;
    // never descend into a subtree of zero mass, so the leaf found always has positive priority.
    if (left > 0.0 && (mass < left || right <= 0.0)) {
      node = 2 * node;
    } else {
      mass -= left;
      node = 2 * node + 1;
    }
  }
  return node - leaves_;
}

}  // namespace batchirl::rl
