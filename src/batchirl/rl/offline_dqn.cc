#include "batchirl/rl/offline_dqn.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>

#include "batchirl/core/error.h"
#include "batchirl/core/fnv1a.h"
#include "batchirl/core/progress.h"
#include "batchirl/data/normalizer.h"
#include "batchirl/rl/dqn_checkpoint.h"

namespace batchirl::rl {

RewardFn dataset_rewards() {
  return [](const Dataset& d, std::span<const int64_t> idx, std::span<double> out) {
    for (std::size_t i = 0; i < idx.size(); ++i) out[i] = d.rewards[idx[i]];
  };
}

namespace {

// A settings file has no checkpoint path; the caller sets it.
void check_for_run(const OfflineDqnSettings& s) {
  validate(s);
  require(s.checkpoint_every == 0 || !s.checkpoint_path.empty(),
          "dqn settings: checkpoint_every > 0 needs a checkpoint_path");
}

// A resumed run may go on longer or checkpoint at another cadence.
const std::initializer_list<const char*> kOfflineMayChange = {"max_iterations", "checkpoint_every"};

void check_offline_dataset(const Dataset& d, const char* which) {
  require(d.action_kind == ActionKind::kDiscrete, "offline dqn: {} set must have discrete actions",
          which);
  require(d.num_actions > 0, "offline dqn: {} set has no actions (num_actions 0)", which);
  require_next_observations(d, fmt::format("offline dqn ({} set)", which));
}

// Copies the transitions idx of d (normalised), with rewards from the callback.
void gather_transitions(const Dataset& d, const std::vector<int64_t>& idx, const RewardFn& reward,
                        const std::optional<nn::Normalizer>& norm, Transitions& t) {
  const auto n = static_cast<Eigen::Index>(idx.size());
  t.resize(n, d.obs_dim());
  for (Eigen::Index i = 0; i < n; ++i) {
    t.obs.row(i) = d.observations.row(idx[i]);
    t.next_obs.row(i) = d.next_observations.row(idx[i]);
    t.actions[i] = d.actions[idx[i]];
    t.terminated[i] = d.terminated[idx[i]];  // truncated transitions bootstrap
  }
  if (norm) {
    norm->apply(t.obs);
    norm->apply(t.next_obs);
  }
  std::vector<double> r(idx.size());
  if (n > 0) reward(d, idx, r);
  for (Eigen::Index i = 0; i < n; ++i) {
    require(std::isfinite(r[i]), "offline dqn: reward of transition {} is not finite", idx[i]);
    t.rewards[i] = static_cast<float>(r[i]);
  }
}

uint64_t fingerprint(const Transitions& t) {
  uint64_t h = fnv1a(t.obs.data(), sizeof(float) * static_cast<std::size_t>(t.obs.size()));
  h = fnv1a(t.actions.data(), sizeof(int) * t.actions.size(), h);
  return fnv1a(t.rewards.data(), sizeof(float) * t.rewards.size(), h);
}

}  // namespace

OfflineDqn::OfflineDqn(const Dataset& train, const Dataset& validation, const RewardFn& reward,
                       const OfflineDqnSettings& settings, std::shared_ptr<const Policy> behavior)
    : s_(settings), behavior_(s_.bcq_threshold > 0 ? std::move(behavior) : nullptr) {
  check_for_run(s_);
  check_offline_dataset(train, "train");
  require(train.num_transitions() > 0, "offline dqn: the train set is empty");
  require(static_cast<bool>(reward), "offline dqn: no reward function given");
  const bool has_val = validation.num_transitions() > 0;
  if (has_val) {
    check_offline_dataset(validation, "validation");
    require(validation.obs_dim() == train.obs_dim() && validation.num_actions == train.num_actions,
            "offline dqn: validation set ({} obs, {} actions) differs from train ({}, {})",
            validation.obs_dim(), validation.num_actions, train.obs_dim(), train.num_actions);
  }
  const bool constrained = s_.bcq_threshold > 0;
  if (constrained) {
    require(behavior_ != nullptr, "offline dqn: bcq_threshold > 0 needs a behaviour policy");
    require(
        behavior_->obs_dim() == train.obs_dim() && behavior_->num_actions() == train.num_actions,
        "offline dqn: the behaviour policy does not fit the data");
  }
  if (s_.offline_normalize) {
    const Normalizer fit = Normalizer::fit(train);
    norm_ = nn::make_normalizer(fit.mean, fit.std);
  }
  std::vector<int64_t> idx(static_cast<std::size_t>(train.num_transitions()));
  std::iota(idx.begin(), idx.end(), 0);
  gather_transitions(train, idx, reward, norm_, train_);
  if (has_val) {
    std::vector<int64_t> vidx(static_cast<std::size_t>(validation.num_transitions()));
    std::iota(vidx.begin(), vidx.end(), 0);
    if (static_cast<int64_t>(vidx.size()) > s_.val_max_transitions) {
      Pcg64 pick(s_.seed + 3);
      pick.shuffle(vidx.begin(), vidx.end());
      vidx.resize(static_cast<std::size_t>(s_.val_max_transitions));
      std::sort(vidx.begin(), vidx.end());
    }
    gather_transitions(validation, vidx, reward, norm_, val_);
    if (constrained) {
      RowMatrixF raw(static_cast<Eigen::Index>(vidx.size()), validation.obs_dim());
      for (std::size_t k = 0; k < vidx.size(); ++k)
        raw.row(static_cast<Eigen::Index>(k)) = validation.next_observations.row(vidx[k]);
      support_penalty(*behavior_, raw, s_.bcq_threshold, val_.next_penalty);
    }
  }
  // Behaviour policies take raw observations (they own their normalisation).
  if (constrained)
    support_penalty(*behavior_, train.next_observations, s_.bcq_threshold, train_.next_penalty);
  data_fingerprint_ = fingerprint(train_);
  const auto n = static_cast<std::size_t>(train.num_transitions());
  learner_ =
      std::make_unique<QLearner>(train.obs_dim(), train.num_actions, s_, n, s_.max_iterations);
  learner_->replay().fill();  // slot i = train transition i
}

OfflineResult OfflineDqn::run(int64_t until_iteration) {
  const int64_t end =
      until_iteration < 0 ? s_.max_iterations : std::min(until_iteration, s_.max_iterations);
  Progress progress("offline dqn", static_cast<uint64_t>(s_.max_iterations), s_.quiet);
  auto extra = [&] { return fmt::format("val loss {:.4g}", last_val_loss_); };
  while (!converged_ && iter_ < end) {
    learner_->update(train_, iter_);
    ++iter_;
    if (val_.size() > 0 && iter_ % s_.val_check_every == 0) {
      last_val_loss_ = validation_loss();
      val_history_.emplace_back(iter_, last_val_loss_);
      if (last_val_loss_ < s_.val_loss_target) converged_ = true;
    }
    if (s_.checkpoint_every > 0 && iter_ % s_.checkpoint_every == 0)
      save_checkpoint(s_.checkpoint_path);
    if (iter_ % 1000 == 0) progress.update(static_cast<uint64_t>(iter_), extra());
  }
  progress.finish(extra());
  OfflineResult res;
  res.policy = std::make_shared<QPolicy>(learner_->online(), norm_);
  res.acting = res.policy;
  if (behavior_) {
    res.acting =
        std::make_shared<SupportConstrainedPolicy>(res.policy, behavior_, s_.bcq_threshold);
  }
  res.iterations = iter_;
  res.converged = converged_;
  res.final_val_loss = last_val_loss_;
  res.val_history = val_history_;
  return res;
}

void OfflineDqn::save_checkpoint(const std::filesystem::path& path) const {
  write_dqn_checkpoint(path, "offline", [&](DqnCheckpointWriter& w) {
    write_settings(w, settings_to_json(s_), kOfflineMayChange);
    w.ints("data_fingerprint", {std::bit_cast<int64_t>(data_fingerprint_)});
    write_learner(w, *learner_);
    w.ints("counters", {iter_, converged_ ? 1 : 0});
    w.doubles("last_val_loss", {last_val_loss_});
    std::vector<double> h;
    for (const auto& [it, loss] : val_history_) h.insert(h.end(), {static_cast<double>(it), loss});
    w.doubles("val_history", h);
  });
}

std::unique_ptr<OfflineDqn> OfflineDqn::resume(const Dataset& train, const Dataset& validation,
                                               const RewardFn& reward,
                                               const OfflineDqnSettings& settings,
                                               const std::filesystem::path& checkpoint,
                                               std::shared_ptr<const Policy> behavior) {
  auto d = std::make_unique<OfflineDqn>(train, validation, reward, settings, std::move(behavior));
  read_dqn_checkpoint(checkpoint, "offline", [&](DqnCheckpointReader& r) {
    check_settings(r, settings_to_json(d->s_), kOfflineMayChange);
    require(std::bit_cast<uint64_t>(r.ints("data_fingerprint", 1)[0]) == d->data_fingerprint_,
            "{}: checkpoint was written for a different train set or reward", r.where());
    read_learner(r, *d->learner_);
    const std::vector<int64_t> c = r.ints("counters", 2);
    d->iter_ = c[0];
    d->converged_ = c[1] != 0;
    const std::vector<double> lv = r.doubles("last_val_loss");
    require(lv.size() == 1, "{}: last_val_loss: expected one value", r.where());
    d->last_val_loss_ = lv[0];
    const std::vector<double> h = r.doubles("val_history");
    require(h.size() % 2 == 0, "{}: val_history: odd length", r.where());
    for (std::size_t i = 0; i < h.size(); i += 2)
      d->val_history_.emplace_back(static_cast<int64_t>(h[i]), h[i + 1]);
  });
  return d;
}

OfflineResult train_offline(const Dataset& train, const Dataset& validation, const RewardFn& reward,
                            const OfflineDqnSettings& settings,
                            std::shared_ptr<const Policy> behavior) {
  OfflineDqn dqn(train, validation, reward, settings, std::move(behavior));
  return dqn.run();
}

}  // namespace batchirl::rl
