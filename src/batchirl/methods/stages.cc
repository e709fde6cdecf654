#include "batchirl/methods/stages.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/irl/batch_al.h"
#include "batchirl/rl/action_match.h"
#include "batchirl/rl/q_policy.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

json vector_json(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

RewardRanking reward_ranking(const Dataset& d, const RowMatrixF& q,
                             const std::vector<double>& r_expert) {
  const int num_actions = static_cast<int>(q.cols());
  RewardRanking out;
  for (int64_t i = 0; i < d.num_transitions(); ++i) {
    const int a = d.actions[static_cast<std::size_t>(i)];
    double others = 0;
    for (int b = 0; b < num_actions; ++b)
      if (b != a) others += q(i, b) - q(i, a);  // r(s,b) − r(s,a)
    out.expert_action += r_expert[static_cast<std::size_t>(i)];
    out.other_actions += r_expert[static_cast<std::size_t>(i)] +
                         (num_actions > 1 ? others / (num_actions - 1) : 0.0);
  }
  out.expert_action /= static_cast<double>(d.num_transitions());
  out.other_actions /= static_cast<double>(d.num_transitions());
  return out;
}

const Split& fit_split(const MethodContext& ctx, Split& storage) {
  if (ctx.config.tril.stopping == il::TrilStopping::kValidation) return ctx.split;
  storage.train = ctx.data;
  storage.validation = ctx.data;
  storage.test = ctx.data.empty_like();
  storage.train_episodes = ctx.split.train_episodes;
  storage.train_episodes.insert(storage.train_episodes.end(), ctx.split.validation_episodes.begin(),
                                ctx.split.validation_episodes.end());
  std::sort(storage.train_episodes.begin(), storage.train_episodes.end());
  storage.validation_episodes = storage.train_episodes;
  storage.overlapping = true;
  return storage;
}

Pi0 pi0_stage(const MethodContext& ctx, bool bc, const std::string& file) {
  const bool reuse = ctx.resume && fs::exists(ctx.out_dir / file);
  Pi0 p;
  p.file = file;
  Split storage;
  // Online selection (not batch) only when the run asks for it: the methods bc and tril.
  const il::QSelection selection = pi0_online_selection(ctx, bc ? "bc" : "tril");
  p.model = reuse ? il::load_tril(ctx.out_dir / file)
            : bc  ? il::train_bc(fit_split(ctx, storage), ctx.config.tril, selection)
                  : il::train_tril(fit_split(ctx, storage), ctx.config.tril, selection);
  if (!reuse) il::save_tril(ctx.out_dir / file, p.model);
  p.policy = std::make_shared<il::TrilPolicy>(p.model);
  ctx.log("{}: {} iterations (best at {}), validation loss {:.4f}, {:.1f}s", p.policy->name(),
          p.model.history.iterations_run, p.model.history.best_iteration,
          p.model.history.best_val_loss, ctx.elapsed_seconds());
  return p;
}

nlohmann::json training_record(int64_t iterations_run, int64_t best_iteration, double best_val,
                               const char* val_key) {
  return {{"iterations_run", iterations_run},
          {"best_iteration", best_iteration},
          {std::string("best_") + val_key, best_val},
          {"returned_untrained", best_iteration == 0}};
}

MethodResult pi0_result(const MethodContext& ctx, const Pi0& pi0, const char* key) {
  MethodResult r;
  r.final_policy = pi0.policy;
  r.final_policy_record = {{"kind", "file"}, {"path", pi0.file}};
  record_pi0_training(pi0, key, r.extra);
  record_online_selection(ctx, pi0.model.history, r);
  return r;
}

void record_pi0_training(const Pi0& pi0, const char* key, nlohmann::json& extra) {
  const il::TrilHistory& h = pi0.model.history;
  extra[key] = training_record(h.iterations_run, h.best_iteration, h.best_val_loss, "val_loss");
  if (!h.kfold_unit.empty()) {  // [tril] stopping = "kfold": what chose the step count
    extra["kfold"] = {
        {"unit", h.kfold_unit},
        {"folds", h.kfold_folds},
        {"chosen_iterations", h.best_iteration},
        {"iterations", h.kfold_iterations},
        {"select", pi0.model.settings.kfold_select == il::KFoldSelect::kLoss ? "loss" : "top1"},
        {"mean_val_loss", h.kfold_mean_val_loss},
        {"mean_val_top1", h.kfold_mean_val_top1}};
  }
}

il::TrilModel tril_features_stage(const MethodContext& ctx, const std::string& file) {
  Split storage;
  il::TrilModel m = il::train_tril(fit_split(ctx, storage), ctx.config.tril);
  il::save_tril(ctx.out_dir / file, m);
  ctx.log("tril (features): {} iterations, {:.1f}s", m.history.iterations_run,
          ctx.elapsed_seconds());
  return m;
}

rl::RewardFn linear_reward(const FeatureMap& phi, const Eigen::VectorXd& w, const Split& split,
                           const RowMatrixD* phi_train, const RowMatrixD* phi_val) {
  return [&phi, w, &split, phi_train, phi_val](const Dataset& d, std::span<const int64_t> idx,
                                               std::span<double> out) {
    require(&d == &split.train || &d == &split.validation,
            "irl: the DQN asked for rewards of an unknown dataset");
    const RowMatrixD* pre = &d == &split.train ? phi_train : phi_val;
    if (pre != nullptr) {
      for (std::size_t k = 0; k < idx.size(); ++k) out[k] = pre->row(idx[k]).dot(w);
      return;
    }
    // Each row is computed independently, so chunking (to bound memory) changes no value.
    constexpr std::size_t kChunk = 4096;
    RowMatrixF obs;
    std::vector<int32_t> act;
    RowMatrixD f;
    for (std::size_t b = 0; b < idx.size(); b += kChunk) {
      const std::size_t e = std::min(idx.size(), b + kChunk);
      obs.resize(static_cast<Eigen::Index>(e - b), d.obs_dim());
      act.resize(e - b);
      for (std::size_t k = b; k < e; ++k) {
        obs.row(static_cast<Eigen::Index>(k - b)) = d.observations.row(idx[k]);
        act[k - b] = d.actions[static_cast<std::size_t>(idx[k])];
      }
      phi.features(obs, act, f);
      const Eigen::VectorXd r = f * w;
      for (std::size_t k = b; k < e; ++k) out[k] = r[static_cast<Eigen::Index>(k - b)];
    }
  };
}

SolveResult solve_stage(const MethodContext& ctx, const Pi0& pi0, const rl::RewardFn& reward,
                        uint64_t seed, const std::string& file, json meta) {
  rl::OfflineDqnSettings s = ctx.config.dqn;
  s.seed = seed;
  rl::OfflineResult r =
      rl::train_offline(ctx.split.train, ctx.split.validation, reward, s, pi0.policy);
  if (s.bcq_threshold > 0) {
    meta["behavior"] = "../" + pi0.file;  // relative to the policy file
    meta["bcq_threshold"] = s.bcq_threshold;
  }
  r.policy->save(ctx.out_dir / file, meta.dump());
  ctx.log("{}: offline DQN {} iterations, validation TD loss {:.4g}{}", file, r.iterations,
          r.final_val_loss, r.converged ? " (converged)" : "");
  return {r.acting, r.iterations};
}

namespace {

// progress.json: the μ and policy file of every finished IRL iteration, for resume.
json load_progress(const fs::path& out_dir) {
  const fs::path p = out_dir / "progress.json";
  if (!fs::exists(p)) return json{{"mu", json::object()}, {"dqn_iterations", json::object()}};
  json j;
  try {
    j = json::parse(read_text_file(p));
  } catch (const json::exception& e) {
    fail("{}: not valid JSON: {}", p.string(), e.what());
  }
  // What resume reads from it, checked up front: a hand-edited or foreign file is an input error.
  const std::string where = p.string();
  require(j.is_object() && j.contains("mu") && j["mu"].is_object() &&
              j.contains("dqn_iterations") && j["dqn_iterations"].is_object(),
          "{}: must be an object with objects \"mu\" and \"dqn_iterations\"", where);
  for (const auto& [key, mu] : j["mu"].items()) {
    require(mu.is_array() && !mu.empty(), "{}: mu.{}: must be a non-empty array of numbers", where,
            key);
    for (const json& x : mu) {
      require(x.is_number() && std::isfinite(x.get<double>()),
              "{}: mu.{}: must hold finite numbers only", where, key);
    }
  }
  for (const auto& [key, n] : j["dqn_iterations"].items()) {
    require(n.is_number_integer() && n.get<int64_t>() >= 0,
            "{}: dqn_iterations.{}: must be an integer >= 0", where, key);
  }
  return j;
}

}  // namespace

double terminated_share(const Dataset& d) {
  if (d.num_episodes() == 0) return 0.0;
  int ended = 0;
  for (int e = 0; e < d.num_episodes(); ++e) ended += d.terminated[d.episode_end(e) - 1] != 0;
  return static_cast<double>(ended) / d.num_episodes();
}

std::vector<BatchAlProblem::ContrastMu> contrast_stage(const MethodContext& ctx,
                                                       const MuEstimate& estimate,
                                                       const MuEstimate& imagine) {
  std::vector<BatchAlProblem::ContrastMu> out;
  const RandomPolicy uniform(ctx.data.obs_dim(), ctx.data.num_actions);
  Contrast contrast = ctx.config.al.contrast;
  if (contrast == Contrast::kAuto) {
    const double share = terminated_share(ctx.split.train);
    const bool model = share >= 0.5 && static_cast<bool>(imagine);
    ctx.log("contrast auto: {:.2f} of the train split's episodes end terminated{} -> {}", share,
            imagine ? "" : " (no transition model)", model ? "uniform_model" : "uniform");
    contrast = model ? Contrast::kUniformModel : Contrast::kUniform;
  }
  if (contrast == Contrast::kUniform) {
    out.push_back({"uniform", estimate(uniform), "off_policy"});
  } else if (contrast == Contrast::kUniformModel) {
    require(static_cast<bool>(imagine),
            "[al] contrast = \"uniform_model\": method {} has no transition model (tril+dsfn "
            "has)",
            ctx.config.method);
    out.push_back({"uniform", imagine(uniform), "model_rollouts"});
  }
  for (const auto& c : out)
    ctx.log("contrast {} ({}): |mu| = {:.4f}", c.name, c.estimated_by, c.mu.norm());
  return out;
}

namespace {

// Greedy actions (lowest index on ties) of a policy on the rows of obs.
std::vector<int32_t> greedy_actions(const Policy& p, const RowMatrixF& obs) {
  ActionBatch actions;
  p.act(obs, nullptr, actions);
  return std::move(actions.indices);
}

}  // namespace

MethodResult apprenticeship_stage(const MethodContext& ctx, const Pi0& behavior,
                                  const LoopStart& start, const FeatureMap& phi,
                                  const RowMatrixD* phi_train, const RowMatrixD* phi_val,
                                  const BatchAlProblem& problem, const MuOfPolicy& mu_of) {
  const IrlConfig& config = ctx.config;
  std::vector<std::string> policy_files{start.file};
  std::vector<int64_t> dqn_iterations{0};
  json progress = ctx.resume ? load_progress(ctx.out_dir)
                             : json{{"mu", json::object()}, {"dqn_iterations", json::object()}};
  auto save_progress = [&] {
    write_text_atomically(ctx.out_dir / "progress.json", progress.dump());
  };

  BatchAlStages stages;
  stages.validation_accuracy = [&](const Policy& p) {
    return top1_accuracy(p, ctx.split.validation);
  };
  // Resume wraps the two expensive stages: a recorded μ or policy is reused, not recomputed.
  stages.estimate_mu = [&](const Policy& p, int i) -> Eigen::VectorXd {
    const std::string key = std::to_string(i);
    if (progress["mu"].contains(key)) {
      std::vector<double> mu = progress["mu"][key].get<std::vector<double>>();
      require(static_cast<Eigen::Index>(mu.size()) == problem.mu_expert.size(),
              "{}: mu.{}: {} values, the run's features have {}",
              (ctx.out_dir / "progress.json").string(), key, mu.size(), problem.mu_expert.size());
      ctx.log("pi_{}: feature expectation reused from progress.json", i);
      return Eigen::Map<const Eigen::VectorXd>(mu.data(), static_cast<Eigen::Index>(mu.size()));
    }
    Eigen::VectorXd mu = mu_of(p, i);
    progress["mu"][key] = vector_json(mu);
    save_progress();
    return mu;
  };
  stages.solve_mdp = [&](const Eigen::VectorXd& w, int i) -> std::shared_ptr<const Policy> {
    const std::string file = fmt::format("policies/pi_{}.h5", i);
    const std::string key = std::to_string(i);
    if (progress["dqn_iterations"].contains(key) && fs::exists(ctx.out_dir / file)) {
      ctx.log("{}: reused from an earlier run (resume)", file);
      policy_files.push_back(file);
      dqn_iterations.push_back(progress["dqn_iterations"][key].get<int64_t>());
      return load_policy_file(ctx.out_dir / file);
    }
    SolveResult r = solve_stage(ctx, behavior, linear_reward(phi, w, ctx.split, phi_train, phi_val),
                                config.dqn.seed + 7919ULL * static_cast<uint64_t>(i) + config.seed,
                                file, json{{"kind", "dqn"}, {"iteration", i}});
    policy_files.push_back(file);
    dqn_iterations.push_back(r.iterations);
    progress["dqn_iterations"][key] = r.iterations;
    save_progress();
    return r.acting;
  };

  BatchAlSettings al_settings = config.al;
  al_settings.seed = config.al.seed + 104729ULL * config.seed;  // trials draw their own bootstrap
  const BatchAlResult al = run_batch_al(problem, start.policy, stages, al_settings);
  if (config.al.stop_rule == StopRule::kNoise) {
    ctx.log("noise tolerance {:.4g} (bootstrap {:.4g}, contrast {:.4g})", al.tolerance,
            al.tolerance_bootstrap, al.tolerance_contrast);
  }

  // The batch's states, for what the support constraint leaves and how far each π_i moved from
  // the behaviour model.
  RowMatrixF states(ctx.split.train.observations.rows() + ctx.split.validation.observations.rows(),
                    ctx.split.train.obs_dim());
  states << ctx.split.train.observations, ctx.split.validation.observations;
  const std::vector<int32_t> behavior_actions = greedy_actions(*behavior.policy, states);
  json support = nullptr;
  if (config.dqn.bcq_threshold > 0) {
    support = {{"threshold", config.dqn.bcq_threshold},
               {"multi_action_share",
                rl::multi_action_share(*behavior.policy, states, config.dqn.bcq_threshold)},
               {"states", states.rows()}};
  }

  std::vector<json> history;
  for (const BatchAlIteration& row : al.history) {
    const std::vector<int32_t> acts = greedy_actions(*al.policies[row.iteration], states);
    std::size_t same = 0;
    for (std::size_t k = 0; k < acts.size(); ++k) same += acts[k] == behavior_actions[k] ? 1 : 0;
    const double agreement =
        acts.empty() ? 0.0 : static_cast<double>(same) / static_cast<double>(acts.size());
    // Empirical value error (thesis Definition 3) under the returned reward w: the gap in value
    // wᵀμ between the expert's demonstrations and π_i, in the (1−γ)-scaled units of μ.
    const double eve = al.w.size() > 0 ? std::abs(al.w.dot(problem.mu_expert - row.mu)) : 0.0;
    ctx.log(
        "pi_{}: validation top-1 {:.4f}, gap {:.4f}{}, margin {:.4f}, same action as pi0 {:.3f}",
        row.iteration, row.validation_top1, row.gap, row.matched ? " (matched)" : "", row.margin,
        agreement);
    history.push_back({{"iteration", row.iteration},
                       {"policy", policy_files[row.iteration]},
                       {"validation_top1", row.validation_top1},
                       {"gap", row.gap},
                       {"matched", row.matched},
                       {"margin", row.margin},
                       {"empirical_value_error", eve},
                       {"same_action_as_behavior", agreement},
                       {"dqn_iterations", dqn_iterations[row.iteration]},
                       {"mu", vector_json(row.mu)},
                       {"w", vector_json(row.w)}});
  }
  MethodResult out;
  out.final_policy = al.final_policy;
  out.stop_reason = al.stop_reason;
  out.chosen = al.chosen;
  out.iterations = static_cast<int>(al.policies.size()) - 1;
  if (al.chosen >= 0 && policy_files[al.chosen].empty()) {
    // The uniform start returned (no loop policy was made): say so in the record.
    out.final_policy_record = {
        {"kind", "random"}, {"obs_dim", ctx.data.obs_dim()}, {"num_actions", ctx.data.num_actions}};
  } else if (al.chosen >= 0) {
    out.final_policy_record = {{"kind", "file"}, {"path", policy_files[al.chosen]}};
  } else {
    std::vector<std::string> paths;
    std::vector<double> weights;
    for (std::size_t k = 0; k < al.mixture_policy.size(); ++k) {
      const int p = al.mixture_policy[k];
      if (p < 0) continue;
      require(!policy_files[p].empty(), "irl: a mixture cannot include the uniform start");
      paths.push_back(policy_files[p]);
      weights.push_back(std::max(al.mixture[static_cast<Eigen::Index>(k)], 0.0));
    }
    out.final_policy_record = {{"kind", "mixture"}, {"paths", paths}, {"weights", weights}};
  }
  json contrasts = json::object();
  for (const auto& c : problem.contrasts) {
    contrasts[c.name] = {{"gap", (problem.mu_expert - c.mu).norm()},
                         {"mu", vector_json(c.mu)},
                         {"estimated_by", c.estimated_by}};
  }
  out.extra["chosen"] = al.chosen;
  out.extra["mu_expert"] = vector_json(problem.mu_expert);
  out.extra["history"] = history;
  out.extra["stop_rule"] = enum_name(config.al.stop_rule);
  out.extra["tolerance"] = {{"value", al.tolerance},
                            {"bootstrap", al.tolerance_bootstrap},
                            {"contrast", al.tolerance_contrast}};
  out.extra["contrasts"] = contrasts;
  out.extra["support"] = support;
  out.extra["start"] = start.file.empty() ? std::string("uniform") : start.file;

  write_text_atomically(ctx.out_dir / "reward_weights.json",
                        json{{"features", phi.name()},
                             {"dim", phi.dim()},
                             {"w", vector_json(al.w)},
                             {"mixture", vector_json(al.mixture)},
                             {"mixture_members", al.mixture_members}}
                            .dump(2));
  std::string csv =
      "iteration,policy,validation_top1,gap,matched,margin,empirical_value_error,"
      "same_action_as_behavior,dqn_iterations\n";
  for (const auto& h : history) {
    csv +=
        fmt::format("{},{},{},{},{},{},{},{},{}\n", h["iteration"].get<int>(),
                    h["policy"].get<std::string>(), h["validation_top1"].get<double>(),
                    h["gap"].get<double>(), h["matched"].get<bool>() ? 1 : 0,
                    h["margin"].get<double>(), h["empirical_value_error"].get<double>(),
                    h["same_action_as_behavior"].get<double>(), h["dqn_iterations"].get<int64_t>());
  }
  write_text_atomically(ctx.out_dir / "history.csv", csv);
  return out;
}

namespace {
// Online selection through ctx.online (off, every 0, when the run does not ask for it): the
// greedy policy make_policy(network, normalizer) builds is rolled out every `every` steps.
template <typename MakePolicy>
il::QSelection online_selection_with(const MethodContext& ctx, MakePolicy make_policy) {
  const OnlineSelectionSettings& o = ctx.config.online_selection;
  if (o.every == 0) return {};
  require(ctx.online != nullptr, "online_selection: the run has no simulator to select with");
  const OnlineScorer& online = *ctx.online;
  const int episodes = o.episodes;
  return {o.every, [&online, episodes, make_policy](const nn::Network<float>& net,
                                                    const nn::Normalizer& norm) {
            const auto policy = make_policy(net, norm);
            const OnlineScore s = online(policy, episodes);
            return il::QSelectionScore{s.mean_return, s.env_steps};
          }};
}
}  // namespace

il::QSelection q_online_selection(const MethodContext& ctx) {
  return online_selection_with(ctx, [](const nn::Network<float>& net, const nn::Normalizer& norm) {
    return rl::QPolicy(net, norm);
  });
}

il::QSelection pi0_online_selection(const MethodContext& ctx, const std::string& label) {
  if (ctx.online == nullptr) return {};  // tril+dsfn and the baselines' π0: never online
  return online_selection_with(
      ctx, [label](const nn::Network<float>& net, const nn::Normalizer& norm) {
        return il::TrilPolicy(net, norm, label);  // greedy: the action head's argmax
      });
}

void check_pi0_online_selection(const IrlConfig& c) {
  require(c.online_selection.every == 0 || c.tril.stopping == il::TrilStopping::kFixed,
          "online_selection.every: {} chooses its checkpoint online only with tril.stopping = "
          "\"fixed\" (it replaces early stopping), got \"{}\"",
          c.method, enum_name(c.tril.stopping));
}

namespace {
// The record both histories hold (il::QTrainingHistory, il::TrilHistory).
void record_selection(const MethodContext& ctx, const il::SelectionRecord& sel, int64_t steps_run,
                      MethodResult& r) {
  if (sel.empty()) return;
  const OnlineSelectionSettings& o = ctx.config.online_selection;
  const double best = sel.selected_score();
  r.extra["online_selection"] = {{"batch", false},
                                 {"every", o.every},
                                 {"episodes", o.episodes},
                                 {"start_seed", o.start_seed},
                                 {"end_seed", o.end_seed},
                                 {"steps", sel.steps},
                                 {"mean_returns", sel.scores},
                                 {"selected_step", sel.selected_step},
                                 {"selected_return", best},
                                 {"env_steps", sel.env_steps}};
  ctx.log(
      "online selection (not batch): step {} of {}, return {:.1f} over {} episodes; {} "
      "evaluations, {} simulator steps",
      sel.selected_step, steps_run, best, o.episodes, sel.steps.size(), sel.env_steps);
}
}  // namespace

void record_online_selection(const MethodContext& ctx, const il::QTrainingHistory& h,
                             MethodResult& r) {
  record_selection(ctx, h.selection, h.steps_run, r);
}

void record_online_selection(const MethodContext& ctx, const il::TrilHistory& h, MethodResult& r) {
  record_selection(ctx, h.selection, h.iterations_run, r);
}

}  // namespace batchirl
