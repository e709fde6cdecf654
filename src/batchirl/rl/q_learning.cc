#include "batchirl/rl/q_learning.h"

#include <algorithm>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/nn/losses.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl::rl {

void Transitions::resize(Eigen::Index n, int obs_dim) {
  obs.resize(n, obs_dim);
  next_obs.resize(n, obs_dim);
  actions.resize(static_cast<std::size_t>(n));
  rewards.resize(static_cast<std::size_t>(n));
  terminated.resize(static_cast<std::size_t>(n));
}

void double_dqn_targets(const RowMatrixF& q_online_next, const RowMatrixF& q_target_next,
                        std::span<const float> rewards, std::span<const uint8_t> terminated,
                        double gamma, Eigen::VectorXf& targets) {
  const Eigen::Index n = q_online_next.rows();
  require(q_target_next.rows() == n && q_target_next.cols() == q_online_next.cols() &&
              static_cast<Eigen::Index>(rewards.size()) == n &&
              static_cast<Eigen::Index>(terminated.size()) == n,
          "double_dqn_targets: mismatched batch sizes");
  targets.resize(n);
  const float g = static_cast<float>(gamma);
  for (Eigen::Index b = 0; b < n; ++b) {
    // The online network picks a', the target network values it (van Hasselt et al. 2016).
    Eigen::Index best = 0;
    for (Eigen::Index a = 1; a < q_online_next.cols(); ++a)
      if (q_online_next(b, a) > q_online_next(b, best)) best = a;
    const float bootstrap = terminated[b] ? 0.0f : g * q_target_next(b, best);
    targets[b] = rewards[b] + bootstrap;
  }
}

struct UpdateWorkspace {
  RowMatrixF s, s2;
  std::vector<int> a;
  std::vector<float> r;
  std::vector<uint8_t> term;
  Eigen::VectorXf w, y, td;
  RowMatrixF q_next_online, dq;
  RowMatrixF next_penalty;  // batch x |A|, sized on the first batch that has one
  std::vector<double> td_d;

  void resize(int batch, int obs_dim) {
    s.resize(batch, obs_dim);
    s2.resize(batch, obs_dim);
    a.resize(batch);
    r.resize(batch);
    term.resize(batch);
    w.resize(batch);
    td_d.resize(batch);
  }
};

namespace {

std::unique_ptr<Replay> make_replay(const QLearningSettings& s, std::size_t capacity,
                                    int64_t steps) {
  const uint64_t seed = s.seed + 17;  // its own stream, apart from init and ε draws
  if (!s.prioritized) return std::make_unique<UniformReplay>(capacity, seed);
  PrioritizedReplaySettings ps;
  ps.alpha = s.per_alpha;
  ps.eps = s.per_eps;
  ps.beta = LinearSchedule{s.per_beta0, 1.0, steps};
  return std::make_unique<PrioritizedReplay>(capacity, seed, ps);
}

nn::AdamSettings adam_settings(const QLearningSettings& s) {
  nn::AdamSettings a;
  a.lr = s.lr;
  a.eps = s.adam_eps;
  return a;
}

// Copies the sampled transitions (and, when data has them, their s' support penalties) into the
// batch.
void fill_batch(const ReplaySample& sample, const Transitions& data, UpdateWorkspace& ws) {
  const bool penalised = data.next_penalty.rows() > 0;
  if (penalised) ws.next_penalty.resize(ws.s.rows(), data.next_penalty.cols());
  for (std::size_t b = 0; b < sample.slots.size(); ++b) {
    const auto i = static_cast<Eigen::Index>(sample.slots[b]);
    const auto r = static_cast<Eigen::Index>(b);
    ws.s.row(r) = data.obs.row(i);
    ws.s2.row(r) = data.next_obs.row(i);
    ws.a[b] = data.actions[i];
    ws.r[b] = data.rewards[i];
    ws.term[b] = data.terminated[i];
    ws.w[r] = static_cast<float>(sample.weights[r]);
    if (penalised) ws.next_penalty.row(r) = data.next_penalty.row(i);
  }
}

}  // namespace

QLearner::QLearner(int obs_dim, int num_actions, const QLearningSettings& settings,
                   std::size_t replay_capacity, int64_t beta_steps, TargetRule rule)
    : s_(settings), rule_(std::move(rule)) {
  validate(s_);
  require(static_cast<bool>(rule_), "q learner: no target rule given");
  online_ = nn::Network<float>(q_architecture(obs_dim, num_actions, s_.hidden), s_.seed);
  target_ = online_;
  adam_ = nn::Adam<float>(adam_settings(s_), online_.num_params());
  replay_ = make_replay(s_, replay_capacity, beta_steps);
  ws_ = std::make_unique<UpdateWorkspace>();
  ws_->resize(s_.batch_size, obs_dim);
}

QLearner::~QLearner() = default;

double QLearner::update(const Transitions& data, int64_t step) {
  UpdateWorkspace& ws = *ws_;
  const ReplaySample sample = replay_->sample(static_cast<std::size_t>(s_.batch_size), step);
  fill_batch(sample, data, ws);
  ws.q_next_online = online_.forward(0, ws.s2);
  if (data.next_penalty.rows() > 0) ws.q_next_online += ws.next_penalty;
  const RowMatrixF& q_next_target = target_.forward(0, ws.s2);
  rule_(ws.q_next_online, q_next_target, ws.r, ws.term, s_.gamma, ws.y);
  const RowMatrixF& q = online_.forward(0, ws.s);
  const double loss = nn::huber_selected<float>(q, ws.a, ws.y, ws.w, ws.dq, ws.td, s_.huber_delta);
  online_.zero_grad();
  online_.backward(0, ws.dq);
  nn::clip_grad_norm(online_.grads(), s_.grad_clip_norm);
  adam_.step(online_.params(), online_.grads());
  nn::polyak_update(target_.params(), online_.params(), s_.tau);
  for (Eigen::Index b = 0; b < ws.td.size(); ++b) ws.td_d[b] = ws.td[b];
  replay_->update_priorities(sample.slots, ws.td_d);
  return loss;
}

double QLearner::td_loss(const Transitions& data) const {
  const Eigen::Index n = data.size();
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  constexpr Eigen::Index kChunk = 4096;  // bounds the temporaries on large validation sets
  double total = 0.0;
  RowMatrixF dq;
  Eigen::VectorXf y, td;
  const Eigen::VectorXf no_weights;
  for (Eigen::Index lo = 0; lo < n; lo += kChunk) {
    const Eigen::Index m = std::min(kChunk, n - lo);
    const RowMatrixF s2 = data.next_obs.middleRows(lo, m);
    RowMatrixF q_online_next = online_.predict(0, s2);
    if (data.next_penalty.rows() > 0) q_online_next += data.next_penalty.middleRows(lo, m);
    const RowMatrixF q_target_next = target_.predict(0, s2);
    rule_(q_online_next, q_target_next, std::span<const float>(data.rewards).subspan(lo, m),
          std::span<const uint8_t>(data.terminated).subspan(lo, m), s_.gamma, y);
    const RowMatrixF q = online_.predict(0, data.obs.middleRows(lo, m));
    total += static_cast<double>(m) *
             nn::huber_selected<float>(q, std::span<const int>(data.actions).subspan(lo, m), y,
                                       no_weights, dq, td, s_.huber_delta);
  }
  return total / static_cast<double>(n);
}

}  // namespace batchirl::rl
