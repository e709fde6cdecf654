#include "batchirl/rl/replay.h"

#include <algorithm>
#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl::rl {
namespace {

void check_batch(const char* who, std::size_t batch_size, std::size_t size) {
  require(batch_size >= 1, "{}: batch_size must be at least 1 (got 0)", who);
  require(size >= 1, "{}: cannot sample from an empty buffer", who);
}

void check_updates(const char* who, std::span<const std::size_t> slots,
                   std::span<const double> td_errors, std::size_t size) {
  require(slots.size() == td_errors.size(), "{}: {} slots but {} td_errors", who, slots.size(),
          td_errors.size());
  for (std::size_t k = 0; k < slots.size(); ++k) {
    require(slots[k] < size, "{}: slots[{}] = {} is out of range [0, {})", who, k, slots[k], size);
    require(std::isfinite(td_errors[k]), "{}: td_errors[{}] (slot {}) is not finite ({})", who, k,
            slots[k], td_errors[k]);
  }
}

void check_ring(const char* who, std::size_t size, std::size_t next, std::size_t capacity) {
  require(size <= capacity, "{} state: size {} exceeds capacity {}", who, size, capacity);
  require(next < capacity, "{} state: next {} out of range [0, {})", who, next, capacity);
  // Slots fill 0, 1, ... then wrap, so until the ring is full next equals size.
  require(size == capacity || next == size,
          "{} state: next {} must equal size {} before the ring is full", who, next, size);
}

}  // namespace

double LinearSchedule::value(int64_t t) const {
  require(steps >= 0, "linear schedule: steps must be >= 0 (got {})", steps);
  if (steps == 0 || t >= steps) return end;
  if (t <= 0) return start;
  return start + (end - start) * (static_cast<double>(t) / static_cast<double>(steps));
}

// ---- UniformReplay ----

UniformReplay::UniformReplay(std::size_t capacity, uint64_t seed)
    : capacity_(capacity), rng_(seed) {
  require(capacity >= 1, "uniform replay: capacity must be at least 1 (got 0)");
}

std::size_t UniformReplay::add() {
  std::size_t slot = next_;
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
  return slot;
}

void UniformReplay::fill() {
  size_ = capacity_;
  next_ = 0;
}

ReplaySample UniformReplay::sample(std::size_t batch_size, int64_t /*step*/) {
  check_batch("uniform replay", batch_size, size_);
  ReplaySample out;
  out.slots.resize(batch_size);
  for (auto& s : out.slots) s = static_cast<std::size_t>(rng_.below(size_));
  out.weights = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(batch_size));
  return out;
}

void UniformReplay::update_priorities(std::span<const std::size_t> slots,
                                      std::span<const double> td_errors) {
  check_updates("uniform replay", slots, td_errors, size_);
}

UniformReplay::State UniformReplay::state() const { return {size_, next_, rng_.state()}; }

void UniformReplay::set_state(const State& s) {
  check_ring("uniform replay", s.size, s.next, capacity_);
  size_ = s.size;
  next_ = s.next;
  rng_.set_state(s.rng);
}

// ---- PrioritizedReplay ----

PrioritizedReplay::PrioritizedReplay(std::size_t capacity, uint64_t seed,
                                     const PrioritizedReplaySettings& settings)
    : settings_(settings),
      tree_(std::max<std::size_t>(capacity, 1)),
      max_priority_(settings.initial_max_priority),
      rng_(seed) {
  require(capacity >= 1, "prioritized replay: capacity must be at least 1 (got 0)");
  require(std::isfinite(settings.alpha) && settings.alpha >= 0.0,
          "prioritized replay: alpha must be finite and >= 0 (got {})", settings.alpha);
  require(std::isfinite(settings.eps) && settings.eps > 0.0,
          "prioritized replay: eps must be finite and > 0 (got {})", settings.eps);
  require(std::isfinite(settings.beta.start) && settings.beta.start >= 0.0 &&
              std::isfinite(settings.beta.end) && settings.beta.end >= 0.0,
          "prioritized replay: beta start/end must be finite and >= 0 (got {}, {})",
          settings.beta.start, settings.beta.end);
  require(settings.beta.steps >= 0, "prioritized replay: beta steps must be >= 0 (got {})",
          settings.beta.steps);
  require(std::isfinite(settings.initial_max_priority) && settings.initial_max_priority > 0.0,
          "prioritized replay: initial_max_priority must be finite and > 0 (got {})",
          settings.initial_max_priority);
}

std::size_t PrioritizedReplay::add() {
  std::size_t slot = next_;
  tree_.set(slot, max_priority_);
  next_ = (next_ + 1) % capacity();
  size_ = std::min(size_ + 1, capacity());
  return slot;
}

void PrioritizedReplay::fill() {
  std::vector<double> p(capacity(), max_priority_);
  tree_.assign(p);
  size_ = capacity();
  next_ = 0;
}

ReplaySample PrioritizedReplay::sample(std::size_t batch_size, int64_t step) {
  return sample_with_beta(batch_size, settings_.beta.value(step));
}

ReplaySample PrioritizedReplay::sample_with_beta(std::size_t batch_size, double beta) {
  check_batch("prioritized replay", batch_size, size_);
  require(std::isfinite(beta) && beta >= 0.0,
          "prioritized replay: beta must be finite and >= 0 (got {})", beta);
  const double total = tree_.total();
  const double segment = total / static_cast<double>(batch_size);
  // w_i = (N P(i))^-beta / max_j (N P(j))^-beta = (p_min / p_i)^beta: N and the total cancel.
  const double p_min = tree_.min();
  ReplaySample out;
  out.slots.resize(batch_size);
  out.weights.resize(static_cast<Eigen::Index>(batch_size));
  for (std::size_t k = 0; k < batch_size; ++k) {
    double mass = (static_cast<double>(k) + rng_.uniform()) * segment;
    std::size_t slot = tree_.find(mass);
    out.slots[k] = slot;
    out.weights[static_cast<Eigen::Index>(k)] = std::pow(p_min / tree_.get(slot), beta);
  }
  return out;
}

void PrioritizedReplay::update_priorities(std::span<const std::size_t> slots,
                                          std::span<const double> td_errors) {
  check_updates("prioritized replay", slots, td_errors, size_);
  for (std::size_t k = 0; k < slots.size(); ++k) {
    double p = std::pow(std::abs(td_errors[k]) + settings_.eps, settings_.alpha);
    // Huge TD errors can overflow to inf; the tree must stay finite for sampling.
    require(std::isfinite(p) && p > 0.0,
            "prioritized replay: priority of td_errors[{}] = {} is not finite", k, td_errors[k]);
    tree_.set(slots[k], p);
    max_priority_ = std::max(max_priority_, p);
  }
}

double PrioritizedReplay::priority(std::size_t slot) const {
  require(slot < size_, "prioritized replay: slot {} out of range [0, {})", slot, size_);
  return tree_.get(slot);
}

PrioritizedReplay::State PrioritizedReplay::state() const {
  State s;
  s.priorities.resize(size_);
  for (std::size_t i = 0; i < size_; ++i) s.priorities[i] = tree_.get(i);
  s.next = next_;
  s.max_priority = max_priority_;
  s.rng = rng_.state();
  return s;
}

void PrioritizedReplay::set_state(const State& s) {
  check_ring("prioritized replay", s.priorities.size(), s.next, capacity());
  require(std::isfinite(s.max_priority) && s.max_priority > 0.0,
          "prioritized replay state: max_priority must be finite and > 0 (got {})", s.max_priority);
  for (std::size_t i = 0; i < s.priorities.size(); ++i) {
    double p = s.priorities[i];
    require(std::isfinite(p) && p > 0.0,
            "prioritized replay state: priorities[{}] must be finite and > 0 (got {})", i, p);
  }
  tree_.assign(s.priorities);
  size_ = s.priorities.size();
  next_ = s.next;
  max_priority_ = s.max_priority;
  rng_.set_state(s.rng);
}

}  // namespace batchirl::rl
