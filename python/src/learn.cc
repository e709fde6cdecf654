// The learning side: the method registry and batch IRL runs (settings as JSON text, which the
// pure-Python layer makes from a dict), and what a run yields — policies, the learned reward,
// feature maps — plus DSFN μ-models and simulator evaluation.
#include <pybind11/stl.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "batchirl/data/dataset.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/evaluate.h"
#include "batchirl/eval/ope.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/exp/ope.h"
#include "batchirl/irl/dsfn.h"
#include "batchirl/methods/method.h"
#include "batchirl/methods/run_reward.h"
#include "batchirl/methods/run_settings.h"
#include "bindings.h"

namespace batchirl::python {

namespace {

using nlohmann::json;

struct PyPolicy {
  std::shared_ptr<const Policy> p;
};
struct PyFeatureMap {
  std::shared_ptr<const FeatureMap> phi;
};
struct PyReward {
  RunReward r;
};
struct PyMuModel {
  std::shared_ptr<const irl::MuModel> mu;
};

// Observations for a policy or feature map of obs_dim inputs; `single` tells the caller that one
// 1-D observation was given (the result is then one action / one row, not a batch).
RowMatrixF observations(const py::object& x, int obs_dim, const std::string& who,
                        bool* single = nullptr) {
  const py::array obs = as_array(x);
  if (single) *single = obs.ndim() == 1;
  return to_rows_f(obs, who + ": obs", obs_dim);
}

py::object act(const PyPolicy& self, const py::object& obs, std::optional<uint64_t> seed) {
  bool single = false;
  const RowMatrixF o = observations(obs, self.p->obs_dim(), "policy", &single);
  ActionBatch actions;
  {
    py::gil_scoped_release release;
    if (seed) {
      Pcg64 rng(*seed);
      self.p->act(o, &rng, actions);
    } else {
      self.p->act(o, nullptr, actions);
    }
  }
  if (actions.kind == ActionKind::kDiscrete) {
    if (single) return py::int_(actions.indices[0]);
    return py::array_t<int32_t>(static_cast<py::ssize_t>(actions.indices.size()),
                                actions.indices.data());
  }
  py::array_t<float> a = to_numpy(actions.values);
  if (single) return a[py::int_(0)];
  return a;
}

// φ(obs_i, a_i) for a feature map (a reward's included), the inputs checked against it.
RowMatrixD features_of(const FeatureMap& phi, const py::object& obs, const py::object& actions,
                       const std::string& who) {
  const RowMatrixF o = observations(obs, phi.obs_dim(), who);
  const std::vector<int32_t> a = to_int32(actions, who + ": actions");
  check_actions({ActionKind::kDiscrete, a, {}}, ActionSpace::discrete(phi.num_actions()), o.rows(),
                who);
  RowMatrixD out;
  phi.features(o, a, out);
  return out;
}

// The rewards OPE weighs: the dataset's recorded ones, or one given value per transition.
OpeRewards ope_rewards(const Dataset& data, const py::object& rewards) {
  return rewards.is_none() ? recorded_rewards(data)
                           : OpeRewards{"given", to_doubles(rewards, "rewards")};
}

ActionBatch action_batch(const py::object& actions, const ActionSpace& space, int64_t n,
                         const std::string& who) {
  ActionBatch b;
  b.kind = space.kind();
  if (space.is_discrete()) {
    b.indices = to_int32(actions, who + ": actions");
  } else {
    b.values = to_rows_f(actions, who + ": actions", space.dim());
  }
  check_actions(b, space, n, who);
  return b;
}

}  // namespace

void bind_learn(py::module_& m) {
  // ---- policies
  py::class_<PyPolicy>(m, "Policy",
                       "π(a|s) over raw observations. policy(obs) acts greedily (a seed "
                       "samples instead); one 1-D observation gives one action.")
      .def("__call__", &act, py::arg("obs"), py::arg("seed") = py::none())
      .def(
          "probabilities",
          [](const PyPolicy& self, const py::object& obs) {
            const RowMatrixF o = observations(obs, self.p->obs_dim(), "probabilities");
            RowMatrixF probs;
            self.p->probabilities(o, probs);
            return to_numpy(probs);
          },
          py::arg("obs"), "n × |A| float32 table of π(·|s) (Discrete policies).")
      .def(
          "log_prob",
          [](const PyPolicy& self, const py::object& obs, const py::object& actions) {
            const RowMatrixF o = observations(obs, self.p->obs_dim(), "log_prob");
            const ActionBatch a =
                action_batch(actions, self.p->action_space(), o.rows(), "log_prob");
            std::vector<double> out;
            self.p->log_prob(o, a, out);
            return py::array_t<double>(static_cast<py::ssize_t>(out.size()), out.data());
          },
          py::arg("obs"), py::arg("actions"))
      .def(
          "action_scores",
          [](const PyPolicy& self, const py::object& obs) {
            const RowMatrixF o = observations(obs, self.p->obs_dim(), "action_scores");
            RowMatrixF scores;
            self.p->action_scores(o, scores);
            return to_numpy(scores);
          },
          py::arg("obs"), "The scores top-k matching ranks by (Q-values for Q-policies).")
      .def_property_readonly("name", [](const PyPolicy& self) { return self.p->name(); })
      .def_property_readonly("obs_dim", [](const PyPolicy& self) { return self.p->obs_dim(); })
      .def_property_readonly("num_actions",
                             [](const PyPolicy& self) { return self.p->num_actions(); })
      .def("__repr__", [](const PyPolicy& self) {
        return fmt::format("Policy('{}', obs_dim={}, num_actions={})", self.p->name(),
                           self.p->obs_dim(), self.p->num_actions());
      });
  m.def(
      "uniform_policy",
      [](int obs_dim, int num_actions) {
        require(obs_dim > 0 && num_actions > 0,
                "uniform_policy: obs_dim and num_actions must be > 0, got {} and {}", obs_dim,
                num_actions);
        return PyPolicy{std::make_shared<RandomPolicy>(obs_dim, num_actions)};
      },
      py::arg("obs_dim"), py::arg("num_actions"));
  m.def(
      "load_policy", [](const std::string& path) { return PyPolicy{load_policy_file(path)}; },
      py::arg("path"), "A policy file batchirl wrote (an expert model.h5, a run's policies/*).");
  m.def(
      "load_run_policy",
      [](const std::string& run_dir) { return PyPolicy{load_run_policy(run_dir)}; },
      py::arg("run_dir"), "The policy a finished run returned.");

  // ---- feature maps and the learned reward
  py::class_<PyFeatureMap>(m, "FeatureMap", "φ(s,a) ∈ R^d; the reward is r(s,a) = wᵀφ(s,a).")
      .def(
          "__call__",
          [](const PyFeatureMap& self, const py::object& obs, const py::object& actions) {
            return to_numpy(features_of(*self.phi, obs, actions, "features"));
          },
          py::arg("obs"), py::arg("actions"), "n × d float64.")
      .def_property_readonly("dim", [](const PyFeatureMap& s) { return s.phi->dim(); })
      .def_property_readonly("obs_dim", [](const PyFeatureMap& s) { return s.phi->obs_dim(); })
      .def_property_readonly("num_actions",
                             [](const PyFeatureMap& s) { return s.phi->num_actions(); })
      .def_property_readonly("name", [](const PyFeatureMap& s) { return s.phi->name(); });

  py::class_<PyReward>(m, "Reward", "A run's learned reward r(s,a) = wᵀφ(s,a).")
      .def(
          "__call__",
          [](const PyReward& self, const py::object& obs, const py::object& actions) {
            const Eigen::VectorXd r = features_of(*self.r.phi, obs, actions, "reward") * self.r.w;
            return py::array_t<double>(r.size(), r.data());
          },
          py::arg("obs"), py::arg("actions"), "r(s_i, a_i) for each row, float64.")
      .def_property_readonly(
          "weights",
          [](const PyReward& s) { return py::array_t<double>(s.r.w.size(), s.r.w.data()); })
      .def_property_readonly("features", [](const PyReward& s) { return PyFeatureMap{s.r.phi}; })
      .def_property_readonly("method", [](const PyReward& s) { return s.r.method; })
      .def_property_readonly("env_id", [](const PyReward& s) { return s.r.env_id; });
  m.def(
      "load_run_reward",
      [](const std::string& run_dir) { return PyReward{load_run_reward(run_dir)}; },
      py::arg("run_dir"), "Error for a method that learns no reward.");
  m.def("method_learns_reward", &method_learns_reward, py::arg("method"));

  // ---- methods and runs
  m.def("methods", &method_names, "The registered methods (--method values).");
  m.def(
      "_default_settings",
      [] {
        const IrlConfig defaults;
        return to_python(to_json_value(defaults));
      },
      "Every setting of a run with its default (config.toml's tables).");
  m.def(
      "_settings_as_run",
      [](const std::string& settings_json) {
        const IrlConfig c = irl_config_from_json(json::parse(settings_json), "settings");
        return to_python(to_json_value(irl_settings_as_run(c)));
      },
      py::arg("settings_json"));
  m.def(
      "_run_irl",
      [](const Dataset& data, const std::string& out, const std::string& settings_json, bool resume,
         const std::string& data_name) {
        const IrlConfig c = irl_config_from_json(json::parse(settings_json), "settings");
        IrlRunSummary s;
        {
          py::gil_scoped_release release;  // long: TRIL, DSFN and DQN training
          s = run_irl(data, data_name, c, out, resume);
        }
        py::dict d;
        d["method"] = s.method;
        d["stop_reason"] = s.stop_reason;
        d["chosen"] = s.chosen;
        d["iterations"] = s.iterations;
        auto value = [](const std::optional<double>& x) {
          return x ? py::object(py::float_(*x)) : py::object(py::none());
        };
        d["validation_top1"] = value(s.validation_top1);
        d["validation_action_mse"] = value(s.validation_action_mse);
        d["seconds"] = s.seconds;
        return d;
      },
      py::arg("dataset"), py::arg("out"), py::arg("settings_json"), py::arg("resume"),
      py::arg("data_name"));

  // ---- μ-models (DSFN)
  py::class_<PyMuModel>(m, "MuModel",
                        "Feature expectations μ^π(s,a) = E_π[Σ_t γ^t φ(s_t,a_t) | s_0=s, a_0=a] "
                        "of one policy, fitted from a batch alone.")
      .def(
          "mu",
          [](const PyMuModel& self, const py::object& obs, const py::object& actions) {
            const RowMatrixF o = observations(obs, self.mu->obs_dim(), "mu");
            const std::vector<int32_t> a = to_int32(actions, "mu: actions");
            return to_numpy(self.mu->mu(o, a));
          },
          py::arg("obs"), py::arg("actions"), "n × d: μ(s_i, a_i).")
      .def(
          "mu_all",
          [](const PyMuModel& self, const py::object& obs) {
            return to_numpy(self.mu->mu_all(observations(obs, self.mu->obs_dim(), "mu_all")));
          },
          py::arg("obs"), "n × (|A|·d): μ(s_i, a) for every action, in column block a.")
      .def(
          "mu_of_policy",
          [](const PyMuModel& self, const py::object& initial_obs, const PyPolicy& pi) {
            const Eigen::VectorXd v = self.mu->mu_of_policy(
                observations(initial_obs, self.mu->obs_dim(), "mu_of_policy"), *pi.p);
            return py::array_t<double>(v.size(), v.data());
          },
          py::arg("initial_obs"), py::arg("policy"),
          "μ^π: the mean over the start states of Σ_a π(a|s)·μ(s,a).")
      .def_property_readonly("gamma", [](const PyMuModel& s) { return s.mu->gamma(); })
      .def_property_readonly("dim", [](const PyMuModel& s) { return s.mu->dim(); });
  m.def(
      "_fit_dsfn",
      [](const Dataset& train, const Dataset& validation, const PyFeatureMap& phi,
         const PyPolicy& pi, const std::string& settings_json) {
        const auto s = settings_from_json<irl::DsfnSettings>(json::parse(settings_json), "dsfn");
        py::gil_scoped_release release;
        return PyMuModel{std::make_shared<irl::DsfnModel>(
            irl::Dsfn::fit(train, validation, *phi.phi, *pi.p, s))};
      },
      py::arg("train"), py::arg("validation"), py::arg("features"), py::arg("policy"),
      py::arg("settings_json"));
  m.def(
      "episode_initial_observations",
      [](const Dataset& d) { return to_numpy(irl::episode_initial_observations(d)); },
      py::arg("dataset"));

  // ---- off-policy evaluation (no simulator): FQE and weighted per-decision IS
  m.def(
      "_fqe",
      [](const Dataset& data, const PyPolicy& policy, const py::object& rewards,
         const std::string& settings_json, bool stochastic) {
        const auto s = settings_from_json<FqeSettings>(json::parse(settings_json), "fqe");
        const OpeRewards r = ope_rewards(data, rewards);
        const auto pi = stochastic ? policy.p : as_evaluated(policy.p);
        json j;
        {
          py::gil_scoped_release release;
          j = to_json(fqe(data, *pi, r, s));
        }
        return to_python(j);
      },
      py::arg("dataset"), py::arg("policy"), py::arg("rewards"), py::arg("settings_json"),
      py::arg("stochastic"));
  m.def(
      "_wis",
      [](const Dataset& data, const PyPolicy& policy, const PyPolicy& behaviour,
         const py::object& rewards, const std::string& settings_json, bool stochastic) {
        const auto s = settings_from_json<WisSettings>(json::parse(settings_json), "wis");
        const OpeRewards r = ope_rewards(data, rewards);
        const auto pi = stochastic ? policy.p : as_evaluated(policy.p);
        json j;
        {
          py::gil_scoped_release release;
          j = to_json(wis(data, *pi, *behaviour.p, r, s));
        }
        return to_python(j);
      },
      py::arg("dataset"), py::arg("policy"), py::arg("behaviour"), py::arg("rewards"),
      py::arg("settings_json"), py::arg("stochastic"));

  // `batchirl ope` on a run directory and a dataset file, the defaults read from the run.
  m.def(
      "_run_ope",
      [](const std::string& data, const std::string& run_dir, const std::string& method,
         const std::string& reward, const std::string& behaviour, std::optional<double> gamma,
         const std::string& episodes, bool stochastic, uint64_t seed,
         std::optional<int64_t> iterations) {
        OpeRunOptions o;
        o.data = data;
        o.run_dir = run_dir;
        o.method = method;
        o.reward = reward;
        o.behaviour = behaviour;
        o.gamma = gamma;
        o.episodes = episodes;
        o.stochastic = stochastic;
        o.seed = seed;
        if (iterations) o.fqe.iterations = *iterations;
        json j;
        {
          py::gil_scoped_release release;
          j = run_ope(o);
        }
        return to_python(j);
      },
      py::arg("data"), py::arg("run_dir"), py::arg("method"), py::arg("reward"),
      py::arg("behaviour"), py::arg("gamma"), py::arg("episodes"), py::arg("stochastic"),
      py::arg("seed"), py::arg("iterations"));

  // ---- evaluation in a simulator
  m.def(
      "_evaluate",
      [](const std::string& env_id, const PyPolicy& policy, const PyPolicy* expert,
         const Dataset* heldout, int episodes, uint64_t seed, std::optional<double> gamma) {
        EvalSettings s;
        s.episodes = episodes;
        s.seed = seed;
        s.gamma = gamma;
        require(episodes > 0, "evaluate: episodes must be > 0, got {}", episodes);
        json j;
        {
          py::gil_scoped_release release;
          const std::unique_ptr<Env> env = make_env(env_id);
          j = to_json(evaluate(*env, *policy.p, expert ? expert->p.get() : nullptr, heldout, s));
        }
        return to_python(j);
      },
      py::arg("env_id"), py::arg("policy"), py::arg("expert"), py::arg("heldout"),
      py::arg("episodes"), py::arg("seed"), py::arg("gamma"));
}

}  // namespace batchirl::python
