#include "batchirl/rl/dqn_settings.h"

#include "batchirl/core/error.h"
#include "batchirl/core/limits.h"
#include "batchirl/core/toml_json.h"

namespace batchirl::rl {

namespace {
void positive(bool ok, const char* field) {
  require(ok, "dqn settings: {} must be positive", field);
}
}  // namespace

void validate(const QLearningSettings& s) {
  require(!s.hidden.empty(), "dqn settings: hidden must list at least one layer width");
  for (int h : s.hidden) positive(h > 0, "every hidden width");
  for (int h : s.hidden)
    require(h <= limits::kMaxLayerWidth, "dqn settings: hidden: width {} is over the cap of {}", h,
            limits::kMaxLayerWidth);
  positive(s.lr > 0, "lr");
  positive(s.adam_eps > 0, "adam_eps");
  positive(s.batch_size > 0, "batch_size");
  require(s.gamma >= 0 && s.gamma <= 1, "dqn settings: gamma must be in [0, 1], got {}", s.gamma);
  positive(s.huber_delta > 0, "huber_delta");
  positive(s.grad_clip_norm > 0, "grad_clip_norm");
  require(s.tau > 0 && s.tau <= 1, "dqn settings: tau must be in (0, 1], got {}", s.tau);
  require(s.per_alpha >= 0, "dqn settings: per_alpha must be >= 0");
  require(s.per_beta0 >= 0 && s.per_beta0 <= 1, "dqn settings: per_beta0 must be in [0, 1]");
  positive(s.per_eps > 0, "per_eps");
}

void validate(const OnlineDqnSettings& s) {
  validate(static_cast<const QLearningSettings&>(s));
  positive(s.buffer_capacity > 0, "buffer_capacity");
  require(s.buffer_capacity <= limits::kMaxBufferCapacity,
          "dqn settings: buffer_capacity {} is over the cap of {}", s.buffer_capacity,
          limits::kMaxBufferCapacity);
  positive(s.max_steps > 0, "max_steps");
  require(s.learning_starts >= 0, "dqn settings: learning_starts must be >= 0");
  positive(s.train_every > 0, "train_every");
  positive(s.gradient_steps > 0, "gradient_steps");
  require(s.eps_start >= 0 && s.eps_start <= 1 && s.eps_end >= 0 && s.eps_end <= 1,
          "dqn settings: eps_start and eps_end must be in [0, 1]");
  require(s.eps_fraction >= 0 && s.eps_fraction <= 1,
          "dqn settings: eps_fraction must be in [0, 1]");
  require(s.eval_every >= 0, "dqn settings: eval_every must be >= 0");
  positive(s.eval_episodes > 0, "eval_episodes");
  positive(s.confirm_episodes > 0, "confirm_episodes");
  require(s.checkpoint_every >= 0, "dqn settings: checkpoint_every must be >= 0");
}

void validate(const OfflineDqnSettings& s) {
  validate(static_cast<const QLearningSettings&>(s));
  positive(s.max_iterations > 0, "max_iterations");
  require(s.val_loss_target >= 0, "dqn settings: val_loss_target must be >= 0");
  positive(s.val_check_every > 0, "val_check_every");
  positive(s.val_max_transitions > 0, "val_max_transitions");
  require(s.bcq_threshold >= 0 && s.bcq_threshold <= 1,
          "dqn settings: bcq_threshold must be in [0, 1], got {}", s.bcq_threshold);
  require(s.checkpoint_every >= 0, "dqn settings: checkpoint_every must be >= 0");
}

OnlineDqnSettings load_online_dqn_settings_toml(const std::filesystem::path& path,
                                                const OnlineDqnSettings& base) {
  return settings_from_json(load_toml_as_json(path), path.string(), base);
}

}  // namespace batchirl::rl
