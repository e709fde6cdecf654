#include "batchirl/rl/q_policy.h"

#include <cmath>

#include "batchirl/core/error.h"
#include "batchirl/nn/losses.h"

namespace batchirl::rl {

nn::Architecture q_architecture(int obs_dim, int num_actions, const std::vector<int>& hidden) {
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  // Head gain 1 (not the 0.01 of a policy head): Q-values must reach returns of order 100 quickly.
  arch.parts.push_back(nn::mlp_part("q", hidden, num_actions, nn::Activation::kTanh, 1.0));
  arch.validate("q network");
  return arch;
}

nn::Normalizer box_normalizer(const EnvSpec& spec) {
  nn::Normalizer n;
  n.mean = Eigen::VectorXd::Zero(spec.obs_dim);
  n.std = Eigen::VectorXd::Ones(spec.obs_dim);
  for (int d = 0; d < spec.obs_dim && d < static_cast<int>(spec.obs_low.size()); ++d) {
    const double lo = spec.obs_low[d], hi = spec.obs_high[d];
    if (std::isfinite(lo) && std::isfinite(hi) && hi > lo) {
      n.mean[d] = 0.5 * (lo + hi);
      n.std[d] = 0.5 * (hi - lo);
    }
  }
  return n;
}

QPolicy::QPolicy(nn::Network<float> network, std::optional<nn::Normalizer> normalizer)
    : network_(std::move(network)), normalizer_(std::move(normalizer)) {
  const nn::Architecture& arch = network_.architecture();
  require(arch.parts.size() == 1 && arch.parts[0].name == "q" && arch.parts[0].source.empty() &&
              arch.parts[0].extra_dim == 0 && arch.vectors.empty(),
          "q policy: the network must have exactly one part 'q' on the network input");
  obs_dim_ = arch.input_dim;
  num_actions_ = network_.output_dim(0);
  if (normalizer_)
    require(normalizer_->mean.size() == obs_dim_ && normalizer_->std.size() == obs_dim_,
            "q policy: normaliser has {} entries, network input {}", normalizer_->mean.size(),
            obs_dim_);
}

void QPolicy::q_values(const RowMatrixF& obs, RowMatrixF& q) const {
  require(obs.cols() == obs_dim_, "q policy: observations have {} columns, need {}", obs.cols(),
          obs_dim_);
  if (normalizer_) {
    RowMatrixF x = obs;
    normalizer_->apply(x);
    q = network_.predict(0, x);
  } else {
    q = network_.predict(0, obs);
  }
}

void QPolicy::probabilities(const RowMatrixF& obs, RowMatrixF& probs) const {
  RowMatrixF q;
  q_values(obs, q);
  std::vector<int> best;
  nn::argmax_rows(q, best);
  probs.setZero(obs.rows(), num_actions_);
  for (Eigen::Index b = 0; b < obs.rows(); ++b) probs(b, best[b]) = 1.0f;
}

void QPolicy::action_scores(const RowMatrixF& obs, RowMatrixF& scores) const {
  q_values(obs, scores);
}

void QPolicy::save(const std::filesystem::path& path, const std::string& metadata) const {
  nn::save_model(path, network_, nn::ModelExtras{normalizer_, metadata});
}

std::shared_ptr<QPolicy> QPolicy::load(const std::filesystem::path& path) {
  nn::LoadedModel<float> m = nn::load_model<float>(path);
  try {
    return std::make_shared<QPolicy>(std::move(m.network), std::move(m.extras.normalizer));
  } catch (const Error& e) {
    fail("{}: not a Q-network model: {}", path.string(), e.what());
  }
}

void support_penalty(const Policy& behavior, const RowMatrixF& obs, double threshold,
                     RowMatrixF& penalty) {
  RowMatrixF probs;
  behavior.probabilities(obs, probs);
  penalty.setZero(obs.rows(), probs.cols());
  for (Eigen::Index i = 0; i < probs.rows(); ++i) {
    const float cut = static_cast<float>(threshold) * probs.row(i).maxCoeff();
    for (Eigen::Index a = 0; a < probs.cols(); ++a)
      if (probs(i, a) < cut) penalty(i, a) = kUnsupportedPenalty;
  }
}

double multi_action_share(const Policy& behavior, const RowMatrixF& obs, double threshold) {
  if (obs.rows() == 0) return 0.0;
  RowMatrixF penalty;
  support_penalty(behavior, obs, threshold, penalty);
  Eigen::Index multi = 0;
  for (Eigen::Index i = 0; i < penalty.rows(); ++i) {
    Eigen::Index allowed = 0;
    for (Eigen::Index a = 0; a < penalty.cols(); ++a) allowed += penalty(i, a) == 0.0f ? 1 : 0;
    multi += allowed > 1 ? 1 : 0;
  }
  return static_cast<double>(multi) / static_cast<double>(obs.rows());
}

SupportConstrainedPolicy::SupportConstrainedPolicy(std::shared_ptr<const QPolicy> q,
                                                   std::shared_ptr<const Policy> behavior,
                                                   double threshold)
    : q_(std::move(q)), behavior_(std::move(behavior)), threshold_(threshold) {
  require(q_ && behavior_, "support-constrained policy: needs a Q-policy and a behaviour policy");
  require(q_->obs_dim() == behavior_->obs_dim() && q_->num_actions() == behavior_->num_actions(),
          "support-constrained policy: the Q-policy and the behaviour policy disagree on dims");
  require(threshold_ > 0 && threshold_ <= 1,
          "support-constrained policy: threshold must be in (0, 1], got {}", threshold_);
}

void SupportConstrainedPolicy::action_scores(const RowMatrixF& obs, RowMatrixF& scores) const {
  q_->q_values(obs, scores);
  RowMatrixF penalty;
  support_penalty(*behavior_, obs, threshold_, penalty);
  scores += penalty;
}

void SupportConstrainedPolicy::probabilities(const RowMatrixF& obs, RowMatrixF& probs) const {
  RowMatrixF scores;
  action_scores(obs, scores);
  probs.setZero(obs.rows(), scores.cols());
  for (Eigen::Index i = 0; i < scores.rows(); ++i) {
    Eigen::Index best = 0;
    for (Eigen::Index a = 1; a < scores.cols(); ++a)
      if (scores(i, a) > scores(i, best)) best = a;
    probs(i, best) = 1.0f;
  }
}

}  // namespace batchirl::rl
