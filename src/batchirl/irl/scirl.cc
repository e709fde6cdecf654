#include "batchirl/irl/scirl.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl::irl {

void validate(const ScirlSettings& s) {
  require(s.lstd.gamma >= 0.0 && s.lstd.gamma < 1.0,
          "scirl settings: lstd.gamma must be in [0, 1), got {}", s.lstd.gamma);
  require(std::isfinite(s.margin) && s.margin > 0.0,
          "scirl settings: margin must be finite and > 0, got {}", s.margin);
  require(s.iterations >= 1, "scirl settings: iterations must be >= 1, got {}", s.iterations);
  require(std::isfinite(s.step) && s.step > 0.0, "scirl settings: step must be > 0, got {}",
          s.step);
  require(std::isfinite(s.l2) && s.l2 >= 0.0, "scirl settings: l2 must be >= 0, got {}", s.l2);
  require(s.max_samples >= 1, "scirl settings: max_samples must be >= 1, got {}", s.max_samples);
}

LinearScorePolicy::LinearScorePolicy(std::shared_ptr<const FeatureMap> psi, Eigen::VectorXd v,
                                     std::string name)
    : psi_(std::move(psi)), v_(std::move(v)), name_(std::move(name)) {
  require(psi_ != nullptr, "linear score policy: no feature map");
  require(v_.size() == psi_->dim(), "linear score policy: {} weights for {} features", v_.size(),
          psi_->dim());
  require(v_.allFinite(), "linear score policy: non-finite weights");
}

void LinearScorePolicy::action_scores(const RowMatrixF& obs, RowMatrixF& scores) const {
  scores.resize(obs.rows(), num_actions());
  std::vector<int32_t> a(static_cast<std::size_t>(obs.rows()));
  RowMatrixD f;
  for (int b = 0; b < num_actions(); ++b) {
    std::fill(a.begin(), a.end(), b);
    psi_->features(obs, a, f);
    scores.col(b) = (f * v_).cast<float>();
  }
}

void LinearScorePolicy::probabilities(const RowMatrixF& obs, RowMatrixF& probs) const {
  RowMatrixF scores;
  action_scores(obs, scores);
  probs = RowMatrixF::Zero(obs.rows(), num_actions());
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    probs(i, argmax(std::span<const float>(scores.row(i).data(),
                                           static_cast<std::size_t>(num_actions())))) = 1.0f;
  }
}

ClassifierResult train_structured_classifier(const RowMatrixD& mu_all,
                                             std::span<const int32_t> actions, int num_actions,
                                             const ScirlSettings& settings) {
  validate(settings);
  const Eigen::Index n = mu_all.rows();
  require(n >= 1, "structured classifier: no samples");
  require(num_actions >= 2, "structured classifier: needs >= 2 actions, got {}", num_actions);
  require(static_cast<Eigen::Index>(actions.size()) == n,
          "structured classifier: {} samples but {} labels", n, actions.size());
  require(mu_all.cols() % num_actions == 0 && mu_all.cols() > 0,
          "structured classifier: {} feature columns do not split into {} actions", mu_all.cols(),
          num_actions);
  require(mu_all.allFinite(), "structured classifier: non-finite features");
  for (int32_t a : actions)
    require(a >= 0 && a < num_actions, "structured classifier: label {} out of range [0, {})", a,
            num_actions);
  const Eigen::Index d = mu_all.cols() / num_actions;
  auto block = [&](Eigen::Index i, int a) {
    return mu_all.row(i).segment(static_cast<Eigen::Index>(a) * d, d);
  };

  // J(w), the subgradient and the plain accuracy at w, in one pass.
  Eigen::VectorXd g(d);
  auto evaluate = [&](const Eigen::VectorXd& w, double& accuracy) {
    g.setZero();
    double loss = 0.0;
    int64_t correct = 0;
    Eigen::VectorXd scores(num_actions);
    for (Eigen::Index i = 0; i < n; ++i) {
      const int label = actions[static_cast<std::size_t>(i)];
      for (int a = 0; a < num_actions; ++a) scores[a] = block(i, a).dot(w);
      int plain = 0, star = label;
      double best = scores[label];
      for (int a = 0; a < num_actions; ++a) {
        if (scores[a] > scores[plain]) plain = a;
        const double augmented = scores[a] + (a == label ? 0.0 : settings.margin);
        if (augmented > best) {  // strict: ties keep the label, then the lowest index
          best = augmented;
          star = a;
        }
      }
      correct += plain == label;
      loss += best - scores[label];
      if (star != label) g += (block(i, star) - block(i, label)).transpose();
    }
    g /= static_cast<double>(n);
    g += settings.l2 * w;
    accuracy = static_cast<double>(correct) / static_cast<double>(n);
    return loss / static_cast<double>(n) + 0.5 * settings.l2 * w.squaredNorm();
  };

  ClassifierResult r;
  Eigen::VectorXd w = Eigen::VectorXd::Zero(d);
  double accuracy = 0.0;
  r.objective = evaluate(w, accuracy);
  r.w = w;
  r.train_accuracy = accuracy;
  r.objectives.push_back(r.objective);
  for (int t = 1; t <= settings.iterations; ++t) {
    const double norm = g.norm();
    if (!(norm > 0.0)) break;  // every margin met (and l2 = 0): w is optimal
    w -= (settings.step / (t + 1.0)) * (g / norm);
    const double j = evaluate(w, accuracy);
    r.objectives.push_back(j);
    r.iterations_run = t;
    if (j < r.objective) {
      r.objective = j;
      r.w = w;
      r.best_iteration = t;
      r.train_accuracy = accuracy;
    }
  }
  return r;
}

RowMatrixD scirl_training_mu(const MuModel& model, const RowMatrixF& obs,
                             std::span<const int32_t> actions, const ScirlSettings& settings) {
  const int na = model.num_actions(), d = model.dim();
  if (settings.non_expert_mu == ScirlNonExpertMu::kLstd) return model.mu_all(obs);
  const RowMatrixD expert = model.mu(obs, actions);
  const double gamma = settings.lstd.gamma;
  RowMatrixD out(obs.rows(), static_cast<Eigen::Index>(na) * d);
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    const int label = actions[static_cast<std::size_t>(i)];
    for (int a = 0; a < na; ++a) {
      out.row(i).segment(static_cast<Eigen::Index>(a) * d, d) =
          (a == label ? 1.0 : gamma) * expert.row(i);
    }
  }
  return out;
}

ScirlResult scirl(const Dataset& data, std::shared_ptr<const FeatureMap> phi,
                  std::shared_ptr<const FeatureMap> psi, const Policy* fallback,
                  const ScirlSettings& settings) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(settings);
  LstdMu lstd(data, phi, psi, settings.lstd);  // checks data, phi and psi
  ScirlResult r;
  r.expert_mu =
      std::make_shared<LstdMuModel>(lstd.fit_next_probs(expert_next_action_probs(data, fallback)));

  // The classifier's samples: every transition, or a seeded uniform subsample.
  const int64_t n = data.num_transitions();
  std::vector<int64_t> idx(static_cast<std::size_t>(n));
  std::iota(idx.begin(), idx.end(), int64_t{0});
  if (n > settings.max_samples) {
    Pcg64 rng(SeedSequence(settings.seed));
    for (int64_t k = 0; k < settings.max_samples; ++k) {
      const auto j = k + static_cast<int64_t>(rng.below(static_cast<uint64_t>(n - k)));
      std::swap(idx[static_cast<std::size_t>(k)], idx[static_cast<std::size_t>(j)]);
    }
    idx.resize(static_cast<std::size_t>(settings.max_samples));
    std::sort(idx.begin(), idx.end());
  }
  RowMatrixF obs(static_cast<Eigen::Index>(idx.size()), data.obs_dim());
  std::vector<int32_t> actions(idx.size());
  for (std::size_t k = 0; k < idx.size(); ++k) {
    obs.row(static_cast<Eigen::Index>(k)) = data.observations.row(idx[k]);
    actions[k] = data.actions[static_cast<std::size_t>(idx[k])];
  }
  r.samples = static_cast<int64_t>(idx.size());
  const RowMatrixD mu = scirl_training_mu(*r.expert_mu, obs, actions, settings);
  r.classifier = train_structured_classifier(mu, actions, data.num_actions, settings);
  r.w = r.classifier.w;
  // wᵀμ(s,a) = wᵀξᵀψ(s,a) = (ξw)ᵀψ(s,a).
  r.policy = std::make_shared<LinearScorePolicy>(r.expert_mu->psi_ptr(), r.expert_mu->xi() * r.w);
  RowMatrixF probs;
  r.policy->probabilities(obs, probs);
  int64_t match = 0;
  for (std::size_t k = 0; k < actions.size(); ++k)
    match += probs(static_cast<Eigen::Index>(k), actions[k]) == 1.0f;
  r.train_match = static_cast<double>(match) / static_cast<double>(actions.size());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace batchirl::irl
