// Caps on every size a file can declare (datasets, model files, settings), checked before
// anything of that size is allocated. A value over its cap is a one-line Error naming the file,
// the field and the cap (README, "Limits and locks"). They are far above anything batchirl runs
// (MIMIC-III sepsis: ~250 000 rows of 54 columns; the thesis's networks: 2 x 128 units).
#pragma once

#include <cstdint>

namespace batchirl::limits {

// Values (rows x columns, all fields of a dataset) any one array of a file may declare: 2^28,
// 1 GiB of float32 or 2 GiB of float64.
inline constexpr int64_t kMaxArrayValues = int64_t{1} << 28;
// Rows (transitions, or a Minari episode's steps) of a dataset.
inline constexpr int64_t kMaxTransitions = 100'000'000;
// Columns of an observation (or a continuous action).
inline constexpr int64_t kMaxObsDim = 100'000;
// Discrete actions, declared (num_actions, action_space.n) or inferred from the largest label.
inline constexpr int64_t kMaxActions = 100'000;
// Units of any one network layer (input, hidden or output width).
inline constexpr int64_t kMaxLayerWidth = 100'000;
// Hidden layers of one network part.
inline constexpr int64_t kMaxLayers = 64;
// Weights and biases of one network, all parts together: 2^27 (512 MiB of float32).
inline constexpr int64_t kMaxParameters = int64_t{1} << 27;
// Entries of a replay buffer (online / offline DQN buffer_capacity).
inline constexpr int64_t kMaxBufferCapacity = 100'000'000;

}  // namespace batchirl::limits
