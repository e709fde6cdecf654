#include "batchirl/methods/scirl_method.h"

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/irl/scirl.h"
#include "batchirl/methods/baseline_features.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
using nlohmann::json;

MethodResult run_scirl(const MethodContext& ctx) {
  const IrlConfig& config = ctx.config;
  const Split& split = ctx.split;
  // dataset → π0 (BC) and φ (basis).
  const Pi0 pi0 = baseline_pi0_stage(ctx);
  const BaselineFeatures features = baseline_features_stage(ctx, pi0);
  const FeatureMap& phi = *features.phi;

  // φ → the expert's μ-model (LSTD-μ with the expert's next actions; π0 stands in at
  // truncations) → the classifier on the train split → w.
  irl::ScirlSettings ss = config.baseline.scirl;
  ss.lstd = config.baseline.lstd;
  ss.seed = config.seed;
  const irl::ScirlResult sc = irl::scirl(split.train, features.phi, nullptr, pi0.policy.get(), ss);
  const irl::ClassifierResult& cl = sc.classifier;
  const irl::LstdMuFitInfo& info = sc.expert_mu->info();
  ctx.log(
      "scirl: lstd-mu rank {}/{}{}; classifier J {:.4f} (J(0) = {:.4f}) at iteration {} of {}; "
      "decision rule matches {:.4f} of {} train samples, {:.1f}s",
      info.rank, info.dim_psi, info.fallback ? " (min-norm fallback)" : "", cl.objective,
      cl.objectives.front(), cl.best_iteration, cl.iterations_run, sc.train_match, sc.samples,
      sc.seconds);
  const std::string classifier_file = "policies/scirl_classifier.json";
  write_text_atomically(ctx.out_dir / classifier_file,
                        json{{"kind", "linear_score"},
                             {"name", "scirl"},
                             {"features", features.file_json},
                             {"v", vector_json(sc.policy->weights())}}
                            .dump(2));

  // w → the solver on r = wᵀφ, w scaled to unit norm (the classifier's scale is arbitrary; the
  // max-margin loop's w is unit-norm too, so the solver sees rewards of the same size).
  const double wn = sc.w.norm();
  const Eigen::VectorXd w_unit = wn > 0 ? Eigen::VectorXd(sc.w / wn) : sc.w;
  const std::string dqn_file = "policies/scirl_dqn.h5";
  const SolveResult solved =
      solve_stage(ctx, pi0, linear_reward(phi, w_unit, split, nullptr, nullptr),
                  config.dqn.seed + 7919ULL + config.seed, dqn_file,
                  json{{"kind", "dqn"}, {"method", "scirl"}});
  // SCIRL's classifier needs ≥ 2 actions, so top-1 is defined; top-3 is null for |A| ≤ 3.
  const double top1_classifier = top1_accuracy(*sc.policy, split.validation);
  const double top1_dqn = top1_accuracy(*solved.acting, split.validation);
  const std::optional<double> top3_dqn = top_k_match(*solved.acting, split.validation, 3);
  ctx.log("scirl: validation top-1 classifier {:.4f}, MDP solver {:.4f}", top1_classifier,
          top1_dqn);
  write_text_atomically(ctx.out_dir / "reward_weights.json",
                        json{{"features", phi.name()},
                             {"dim", phi.dim()},
                             {"w", vector_json(w_unit)},
                             {"w_classifier", vector_json(sc.w)}}
                            .dump(2));

  MethodResult r;
  r.final_policy = sc.policy;
  r.final_policy_record = {{"kind", "file"}, {"path", classifier_file}};
  r.extra["features"] = phi.name();
  r.extra["policies"] = {
      {"classifier", {{"path", classifier_file}, {"validation_top1", top1_classifier}}},
      {"mdp_solver",
       {{"path", dqn_file},
        {"validation_top1", top1_dqn},
        {"validation_top3", top3_dqn ? json(*top3_dqn) : json(nullptr)},
        {"dqn_iterations", solved.iterations}}}};
  r.extra["scirl"] = {{"objective", cl.objective},
                      {"objective_at_zero", cl.objectives.front()},
                      {"best_iteration", cl.best_iteration},
                      {"iterations_run", cl.iterations_run},
                      {"classifier_train_accuracy", cl.train_accuracy},
                      {"decision_rule_train_match", sc.train_match},
                      {"samples", sc.samples},
                      {"lstd", lstd_info_json(info)}};
  return r;
}

namespace {

// The decision rule saved as JSON: its feature map is rebuilt (basis refitted and checked, or
// TRIL's model loaded) and v read back.
std::shared_ptr<const Policy> load_linear_score(const json& j, const std::filesystem::path& path) {
  const std::string where = path.string();
  auto phi = load_baseline_features(j.contains("features") ? j["features"] : json(),
                                    path.parent_path(), where);
  std::vector<double> v;
  try {
    v = j.at("v").get<std::vector<double>>();
  } catch (const json::exception&) {
    fail("{}: v: expected a list of numbers", where);
  }
  return std::make_shared<irl::LinearScorePolicy>(
      phi, Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())),
      j.value("name", "scirl"));
}

const bool scirl_registered = register_method({
    .name = kScirlMethod,
    .summary = "SCIRL: LSTD-μ of the expert + structured classifier, decision rule (baseline)",
    .check = check_baseline,
    .run = run_scirl,
    .policy_files = {{"linear_score", load_linear_score}},
});

}  // namespace

}  // namespace batchirl
