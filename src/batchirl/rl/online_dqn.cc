#include "batchirl/rl/online_dqn.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/core/progress.h"
#include "batchirl/rl/dqn_checkpoint.h"
#include "batchirl/rl/rollout.h"

namespace batchirl::rl {

namespace {

// Validated before anything is sized from them; a settings file has no checkpoint path, the
// caller sets it.
const OnlineDqnSettings& checked(const OnlineDqnSettings& s) {
  validate(s);
  require(s.checkpoint_every == 0 || !s.checkpoint_path.empty(),
          "dqn settings: checkpoint_every > 0 needs a checkpoint_path");
  return s;
}

// A resumed run may go on longer or checkpoint at another cadence.
const std::initializer_list<const char*> kOnlineMayChange = {"max_steps", "checkpoint_every"};

}  // namespace

OnlineDqn::OnlineDqn(Env& env, const OnlineDqnSettings& settings)
    : env_(env),
      s_(checked(settings)),
      obs_dim_(env.spec().obs_dim),
      num_actions_(env.spec().num_actions),
      learner_(obs_dim_, num_actions_, s_, static_cast<std::size_t>(s_.buffer_capacity),
               s_.max_steps),
      rng_(settings.seed + 1) {
  target_return_ = std::isnan(s_.target_return) ? env.spec().reward_threshold : s_.target_return;
  if (s_.normalize_observations) norm_ = box_normalizer(env.spec());
  ring_.resize(static_cast<Eigen::Index>(s_.buffer_capacity), obs_dim_);
  best_params_ = learner_.online().params();
}

double OnlineDqn::epsilon() const {
  const double horizon = s_.eps_fraction * static_cast<double>(s_.max_steps);
  const double frac = horizon <= 0 ? 1.0 : std::min(1.0, static_cast<double>(steps_) / horizon);
  return s_.eps_start + frac * (s_.eps_end - s_.eps_start);
}

void OnlineDqn::step_once() {
  if (!in_episode_) {
    env_.reset(s_.seed + 1000000ULL + static_cast<uint64_t>(episodes_));
    in_episode_ = true;
    episode_return_ = 0.0;
  }
  RowMatrixF o(1, obs_dim_);
  auto raw = env_.observation();
  for (int i = 0; i < obs_dim_; ++i) o(0, i) = raw[i];
  if (norm_) norm_->apply(o);
  int action;
  if (rng_.uniform() < epsilon()) {
    action = static_cast<int>(rng_.below(static_cast<uint64_t>(num_actions_)));
  } else {
    const RowMatrixF q = learner_.online().predict(0, o);
    action = argmax(std::span<const float>(q.data(), static_cast<std::size_t>(q.cols())));
  }
  const StepResult r = env_.step(action);
  const auto slot = static_cast<Eigen::Index>(learner_.replay().add());
  ring_.obs.row(slot) = o.row(0);
  auto raw2 = env_.observation();
  for (int i = 0; i < obs_dim_; ++i) o(0, i) = raw2[i];
  if (norm_) norm_->apply(o);
  ring_.next_obs.row(slot) = o.row(0);
  ring_.actions[slot] = action;
  ring_.rewards[slot] = static_cast<float>(r.reward);
  ring_.terminated[slot] = r.terminated ? 1 : 0;  // truncation still bootstraps
  ++steps_;
  episode_return_ += r.reward;
  if (r.terminated || r.truncated) {
    in_episode_ = false;
    ++episodes_;
    recent_returns_.push_back(episode_return_);
    if (recent_returns_.size() > 100) recent_returns_.erase(recent_returns_.begin());
  }
}

void OnlineDqn::train_round() {
  for (int g = 0; g < s_.gradient_steps; ++g) {
    learner_.update(ring_, steps_);
    ++grad_steps_;
  }
}

std::shared_ptr<QPolicy> OnlineDqn::current_policy() const {
  return std::make_shared<QPolicy>(learner_.online(), norm_);
}

std::shared_ptr<QPolicy> OnlineDqn::best_policy() const {
  nn::Network<float> net = learner_.online();
  net.params() = best_params_;
  return std::make_shared<QPolicy>(std::move(net), norm_);
}

void OnlineDqn::evaluate() {
  // Evaluation borrows the training env: save its mid-episode state and put it back afterwards.
  const std::vector<double> state(env_.state().begin(), env_.state().end());
  const int elapsed = env_.elapsed_steps();
  const auto policy = current_policy();
  RolloutSettings rs;
  rs.seed = s_.seed + 2000000ULL;
  rs.episodes = s_.eval_episodes;
  ReturnStats quick = rollout_returns(env_, *policy, rs);
  evals_.push_back({steps_, rs.episodes, quick.mean, quick.std});
  double score = quick.mean;
  bool confirmed = false;
  if (quick.mean >= target_return_) {
    rs.episodes = s_.confirm_episodes;
    ReturnStats full = rollout_returns(env_, *policy, rs);
    evals_.push_back({steps_, rs.episodes, full.mean, full.std});
    score = full.mean;
    confirmed = true;
    if (full.mean >= target_return_) solved_ = true;
  }
  // A confirmed score outranks any short one; within a kind, higher wins.
  if ((confirmed && (!best_confirmed_ || score > best_score_)) ||
      (!confirmed && !best_confirmed_ && score > best_score_)) {
    best_score_ = score;
    best_confirmed_ = confirmed;
    best_params_ = learner_.online().params();
  }
  if (in_episode_) env_.set_state(state, elapsed);
}

bool OnlineDqn::run(int64_t until_step) {
  const auto start = std::chrono::steady_clock::now();
  const double wall0 = wall_seconds_;
  const int64_t end = until_step < 0 ? s_.max_steps : std::min(until_step, s_.max_steps);
  Progress progress("dqn " + env_.spec().id, static_cast<uint64_t>(s_.max_steps), s_.quiet);
  auto extra = [&] {
    double mean = 0.0;
    for (double r : recent_returns_) mean += r;
    if (!recent_returns_.empty()) mean /= static_cast<double>(recent_returns_.size());
    std::string e = fmt::format("episodes {} return {:.1f} eps {:.3f}", episodes_, mean, epsilon());
    if (!evals_.empty())
      e += fmt::format(" eval {:.1f} ({} ep)", evals_.back().mean, evals_.back().episodes);
    return e;
  };
  while (!solved_ && steps_ < end) {
    step_once();
    if (steps_ >= s_.learning_starts && steps_ % s_.train_every == 0) train_round();
    if (s_.eval_every > 0 && steps_ % s_.eval_every == 0) evaluate();
    wall_seconds_ =
        wall0 + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (s_.checkpoint_every > 0 && steps_ % s_.checkpoint_every == 0)
      save_checkpoint(s_.checkpoint_path);
    if (steps_ % 1000 == 0) progress.update(static_cast<uint64_t>(steps_), extra());
  }
  progress.finish(extra());
  return solved_;
}

void OnlineDqn::save_checkpoint(const std::filesystem::path& path) const {
  write_dqn_checkpoint(path, "online", [&](DqnCheckpointWriter& w) {
    w.text("env", env_.spec().id);
    write_settings(w, settings_to_json(s_), kOnlineMayChange);
    write_learner(w, learner_);
    const auto n = static_cast<Eigen::Index>(learner_.replay().size());
    write_transitions(w, ring_, n);
    w.ints("rng", rng_words(rng_.state()));
    w.ints("counters", {steps_, episodes_, grad_steps_, in_episode_ ? 1 : 0,
                        best_confirmed_ ? 1 : 0, solved_ ? 1 : 0, static_cast<int64_t>(n)});
    w.doubles("scalars", {episode_return_, best_score_, wall_seconds_});
    w.doubles("env_state", std::vector<double>(env_.state().begin(), env_.state().end()));
    w.ints("env_elapsed", {env_.elapsed_steps()});
    w.doubles("recent_returns", recent_returns_);
    w.vecf("best_params", best_params_);
    std::vector<double> ev;
    for (const EvalPoint& e : evals_)
      ev.insert(ev.end(),
                {static_cast<double>(e.step), static_cast<double>(e.episodes), e.mean, e.std});
    w.doubles("evaluations", ev);
  });
}

std::unique_ptr<OnlineDqn> OnlineDqn::resume(Env& env, const OnlineDqnSettings& settings,
                                             const std::filesystem::path& checkpoint) {
  auto d = std::make_unique<OnlineDqn>(env, settings);
  read_dqn_checkpoint(checkpoint, "online", [&](DqnCheckpointReader& r) {
    require(r.text("env") == env.spec().id, "{}: checkpoint is for {}, not {}", r.where(),
            r.text("env"), env.spec().id);
    check_settings(r, settings_to_json(d->s_), kOnlineMayChange);
    read_learner(r, d->learner_);
    const std::vector<int64_t> c = r.ints("counters", 7);
    const Eigen::Index n = c[6];
    require(n >= 0 && static_cast<std::size_t>(n) == d->learner_.replay().size(),
            "{}: replay holds {} transitions but the buffer {}", r.where(), n,
            d->learner_.replay().size());
    read_transitions(r, d->ring_, n, d->num_actions_);
    d->rng_.set_state(rng_from_words(r.ints("rng", 6)));
    d->steps_ = c[0];
    d->episodes_ = c[1];
    d->grad_steps_ = c[2];
    d->in_episode_ = c[3] != 0;
    d->best_confirmed_ = c[4] != 0;
    d->solved_ = c[5] != 0;
    const std::vector<double> sc = r.doubles("scalars");
    require(sc.size() == 3, "{}: scalars: expected 3 values", r.where());
    d->episode_return_ = sc[0];
    d->best_score_ = sc[1];
    d->wall_seconds_ = sc[2];
    const std::vector<double> es = r.doubles("env_state");
    const int elapsed = static_cast<int>(r.ints("env_elapsed", 1)[0]);
    if (d->in_episode_) env.set_state(es, elapsed);
    d->recent_returns_ = r.doubles("recent_returns");
    r.vecf("best_params", d->best_params_, d->learner_.online().num_params());
    const std::vector<double> ev = r.doubles("evaluations");
    require(ev.size() % 4 == 0, "{}: evaluations: length not a multiple of 4", r.where());
    for (std::size_t i = 0; i < ev.size(); i += 4)
      d->evals_.push_back(
          {static_cast<int64_t>(ev[i]), static_cast<int>(ev[i + 1]), ev[i + 2], ev[i + 3]});
  });
  return d;
}

}  // namespace batchirl::rl
