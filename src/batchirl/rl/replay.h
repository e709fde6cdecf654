// Replay of transition slots for Double DQN: uniform sampling with replacement, and proportional
// prioritised replay (Schaul et al. 2016, "Prioritized Experience Replay", Algorithm 1) with
// importance-sampling weights and a linearly annealed beta (thesis Table 4.5.3: alpha 0.6, beta0
// 0.9).
//
// A buffer hands out slots in [0, capacity); the caller keeps the transitions (the offline dataset,
// or its own ring of online transitions indexed by slot). fill() makes every slot present at once
// (a fixed dataset of N transitions); add() appends one slot, overwriting the oldest when full.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/rl/sum_tree.h"

namespace batchirl::rl {

// value(t) = start + (end - start) * min(t, steps) / steps; steps 0 means end from t = 0.
struct LinearSchedule {
  double start = 0.9;
  double end = 1.0;
  int64_t steps = 30000;  // thesis Table 4.5.3: DQN runs 30000 training iterations
  double value(int64_t t) const;
};

struct ReplaySample {
  std::vector<std::size_t> slots;  // batch_size slots, each in [0, size())
  Eigen::VectorXd weights;         // importance-sampling weights in (0, 1]; all 1 for uniform
};

// What Double DQN sees: a uniform or prioritised buffer behind one interface.
class Replay {
 public:
  virtual ~Replay() = default;
  virtual std::size_t capacity() const = 0;
  virtual std::size_t size() const = 0;
  // Appends one slot (ring buffer) and returns it; new slots get the current max priority.
  virtual std::size_t add() = 0;
  // Makes all capacity() slots present (a fixed dataset whose transition i is slot i).
  virtual void fill() = 0;
  // batch_size >= 1 slots drawn with replacement; step drives the beta schedule (PER only).
  virtual ReplaySample sample(std::size_t batch_size, int64_t step) = 0;
  // New TD errors for sampled slots; ignored by the uniform buffer (still validated).
  virtual void update_priorities(std::span<const std::size_t> slots,
                                 std::span<const double> td_errors) = 0;
};

class UniformReplay final : public Replay {
 public:
  struct State {
    std::size_t size = 0;
    std::size_t next = 0;  // slot the next add() writes
    Pcg64::State rng{};
  };

  UniformReplay(std::size_t capacity, uint64_t seed);

  std::size_t capacity() const override { return capacity_; }
  std::size_t size() const override { return size_; }
  std::size_t add() override;
  void fill() override;
  ReplaySample sample(std::size_t batch_size, int64_t step = 0) override;
  void update_priorities(std::span<const std::size_t> slots,
                         std::span<const double> td_errors) override;

  State state() const;
  void set_state(const State& s);

 private:
  std::size_t capacity_;
  std::size_t size_ = 0;
  std::size_t next_ = 0;
  Pcg64 rng_;
};

struct PrioritizedReplaySettings {
  double alpha = 0.6;  // priority exponent: p = (|delta| + eps)^alpha (thesis Table 4.5.3)
  double eps = 1e-6;   // keeps zero-error transitions sampleable
  // IS exponent beta, annealed linearly from beta0 = 0.9 (thesis Table 4.5.3) to 1.
  LinearSchedule beta{0.9, 1.0, 30000};
  double initial_max_priority = 1.0;  // Schaul et al.: p_1 = 1
};

class PrioritizedReplay final : public Replay {
 public:
  struct State {
    std::vector<double> priorities;  // p_i for the size occupied slots (alpha already applied)
    std::size_t next = 0;
    double max_priority = 1.0;
    Pcg64::State rng{};
  };

  PrioritizedReplay(std::size_t capacity, uint64_t seed,
                    const PrioritizedReplaySettings& settings = {});

  std::size_t capacity() const override { return tree_.capacity(); }
  std::size_t size() const override { return size_; }
  std::size_t add() override;
  void fill() override;
  // Stratified: the total priority is cut into batch_size equal segments and one slot is drawn
  // from each, so a batch is spread over the whole distribution. beta = settings.beta.value(step).
  ReplaySample sample(std::size_t batch_size, int64_t step) override;
  ReplaySample sample_with_beta(std::size_t batch_size, double beta);
  // p = (|delta| + eps)^alpha for each slot; slots must be present, TD errors finite.
  void update_priorities(std::span<const std::size_t> slots,
                         std::span<const double> td_errors) override;

  double priority(std::size_t slot) const;
  double total_priority() const { return tree_.total(); }
  // Largest priority ever assigned (never decreases), given to new slots.
  double max_priority() const { return max_priority_; }
  double beta(int64_t step) const { return settings_.beta.value(step); }
  const PrioritizedReplaySettings& settings() const { return settings_; }

  State state() const;
  void set_state(const State& s);

 private:
  PrioritizedReplaySettings settings_;
  SumTree tree_;
  std::size_t size_ = 0;
  std::size_t next_ = 0;
  double max_priority_;
  Pcg64 rng_;
};

}  // namespace batchirl::rl
