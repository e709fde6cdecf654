// Sum tree with a companion min tree over N non-negative priorities: O(log N) update and
// prefix-sum search, O(1) total and minimum. The sampling structure behind proportional
// prioritised replay (Schaul et al. 2016, "Prioritized Experience Replay", appendix B.2.1).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace batchirl::rl {

class SumTree {
 public:
  // capacity >= 1 leaves, all empty (priority 0, ignored by min()).
  explicit SumTree(std::size_t capacity);

  std::size_t capacity() const { return capacity_; }

  // Sets leaf i to a finite priority >= 0; throws Error on a bad index or value.
  void set(std::size_t i, double priority);
  // Empties leaf i: it adds 0 to the total and no longer counts for min().
  void clear(std::size_t i);
  // Replaces leaves [0, p.size()) by p and empties the rest, in O(capacity) (no per-leaf walk).
  void assign(std::span<const double> priorities);

  double get(std::size_t i) const;
  bool occupied(std::size_t i) const;
  double total() const { return nodes_[1].sum; }
  // Smallest priority over occupied leaves; +infinity when none is occupied.
  double min() const { return nodes_[1].min; }

  // The leaf i whose cumulative interval [prefix(i), prefix(i) + p_i) holds mass, skipping
  // zero-priority leaves. mass outside [0, total()) (rounding) maps to the nearest positive leaf.
  // Throws Error when total() is 0.
  std::size_t find(double mass) const;

 private:
  void refresh_up(std::size_t node);

  std::size_t capacity_;
  std::size_t leaves_;  // capacity_ rounded up to a power of two
  // Heap layout: node 1 is the root, node k has children 2k and 2k+1, leaves from leaves_ on.
  // Sum and min side by side: an update touches one cache line per level, not two.
  struct Node {
    double sum;
    double min;
  };
  std::vector<Node> nodes_;
};

}  // namespace batchirl::rl
