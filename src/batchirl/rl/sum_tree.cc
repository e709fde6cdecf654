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
  nodes_.assign(2 * leaves_, Node{0.0, kEmpty});
}

void SumTree::refresh_up(std::size_t node) {
  // Recompute each parent from its children (rather than adding a delta) so rounding cannot drift.
  for (node >>= 1; node >= 1; node >>= 1) {
    nodes_[node].sum = nodes_[2 * node].sum + nodes_[2 * node + 1].sum;
    nodes_[node].min = std::min(nodes_[2 * node].min, nodes_[2 * node + 1].min);
  }
}

void SumTree::set(std::size_t i, double priority) {
  require(i < capacity_, "sum tree: index {} out of range [0, {})", i, capacity_);
  require(std::isfinite(priority) && priority >= 0.0,
          "sum tree: priority at index {} must be finite and >= 0 (got {})", i, priority);
  std::size_t node = leaves_ + i;
  nodes_[node] = Node{priority, priority};
  refresh_up(node);
}

void SumTree::clear(std::size_t i) {
  require(i < capacity_, "sum tree: index {} out of range [0, {})", i, capacity_);
  std::size_t node = leaves_ + i;
  nodes_[node] = Node{0.0, kEmpty};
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
  std::fill(nodes_.begin(), nodes_.end(), Node{0.0, kEmpty});
  for (std::size_t i = 0; i < priorities.size(); ++i) {
    nodes_[leaves_ + i] = Node{priorities[i], priorities[i]};
  }
  for (std::size_t node = leaves_ - 1; node >= 1; --node) {
    nodes_[node].sum = nodes_[2 * node].sum + nodes_[2 * node + 1].sum;
    nodes_[node].min = std::min(nodes_[2 * node].min, nodes_[2 * node + 1].min);
  }
}

double SumTree::get(std::size_t i) const {
  require(i < capacity_, "sum tree: index {} out of range [0, {})", i, capacity_);
  return nodes_[leaves_ + i].sum;
}

bool SumTree::occupied(std::size_t i) const {
  require(i < capacity_, "sum tree: index {} out of range [0, {})", i, capacity_);
  return nodes_[leaves_ + i].min != kEmpty;
}

std::size_t SumTree::find(double mass) const {
  require(total() > 0.0, "sum tree: cannot search an empty tree (total priority is 0)");
  require(!std::isnan(mass), "sum tree: search mass is NaN");
  std::size_t node = 1;
  while (node < leaves_) {
    double left = nodes_[2 * node].sum;
    double right = nodes_[2 * node + 1].sum;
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
