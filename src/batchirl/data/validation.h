// Checks a Dataset against its invariants (dataset.h) before anything learns from it: shapes,
// finite values, action ranges, flags only at episode ends. Every reader calls validate(); the
// error names the source (a file) and the field and row at fault.
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include "batchirl/data/dataset.h"

namespace batchirl {

// Throws Error("<source>: <field> row <i>: ...") on the first problem found.
void validate(const Dataset& dataset, std::string_view source);

// Converts discrete actions held as floating point (D4RL stores them as float32) to int32.
// Throws Error naming source, field and row for a non-integer, non-finite or negative value, or
// one >= num_actions when num_actions > 0.
// Labels are also capped: none may be >= limits::kMaxActions (so an inferred count stays under it).
std::vector<int32_t> discrete_actions_from_floats(std::span<const double> values, int num_actions,
                                                  std::string_view source, std::string_view field);

// A declared number of discrete actions (metadata num_actions, a CSV header, action_space.n): 0
// means "not declared" (infer it from the labels); negative or over limits::kMaxActions is an
// Error naming source and field.
int checked_num_actions(int64_t declared, std::string_view source, std::string_view field);

// The count of discrete actions: declared if > 0, else the largest label + 1.
int resolve_num_actions(int declared, const std::vector<int32_t>& actions);

}  // namespace batchirl
