// Datasets: from numpy arrays, from D4RL / Minari / CSV files (and mimic_sepsis cohorts), back
// to files, views of the arrays, and the episode split the pipeline uses.
#include <pybind11/stl.h>

#include <optional>

#include "batchirl/data/dataset.h"
#include "batchirl/data/io.h"
#include "batchirl/data/split.h"
#include "batchirl/data/validation.h"
#include "bindings.h"

namespace batchirl::python {

namespace {

// Episode boundaries: starts as given (E entries from 0, or E + 1 with N last), else where a
// transition is terminated or truncated (the last transition always closes an episode).
std::vector<int64_t> episode_offsets(const std::optional<py::object>& starts,
                                     const std::vector<uint8_t>& terminated,
                                     const std::vector<uint8_t>& truncated, int64_t n) {
  std::vector<int64_t> out;
  if (starts) {
    for (int32_t s : to_int32(*starts, "episode_starts")) out.push_back(s);
    require(!out.empty() && out.front() == 0, "episode_starts: must begin with 0");
    if (out.back() != n) out.push_back(n);
    for (std::size_t i = 1; i < out.size(); ++i)
      require(out[i] > out[i - 1] && out[i] <= n,
              "episode_starts[{}]: must increase and stay within the {} transitions, got {}", i, n,
              out[i]);
    return out;
  }
  out.push_back(0);
  for (int64_t i = 0; i < n; ++i)
    if (terminated[i] || truncated[i] || i == n - 1) out.push_back(i + 1);
  return out;
}

std::vector<uint8_t> flags(const std::optional<py::object>& a, int64_t n, const std::string& what) {
  if (!a) return std::vector<uint8_t>(static_cast<std::size_t>(n), 0);
  const std::vector<double> v = to_doubles(*a, what);
  require(static_cast<int64_t>(v.size()) == n, "{}: expected {} values, got {}", what, n, v.size());
  std::vector<uint8_t> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    require(v[i] == 0 || v[i] == 1, "{}[{}]: expected 0/1 or a bool, got {}", what, i, v[i]);
    out[i] = static_cast<uint8_t>(v[i]);
  }
  return out;
}

Dataset from_arrays(const py::object& observations, const py::object& actions,
                    const py::object& next_observations, const std::optional<py::object>& rewards,
                    const std::optional<py::object>& terminated,
                    const std::optional<py::object>& truncated,
                    const std::optional<py::object>& episode_starts, int num_actions,
                    const std::string& env_id) {
  Dataset d;
  d.env_id = env_id;
  d.observations = to_rows_f(observations, "observations");
  const int64_t n = d.observations.rows();
  require(n > 0, "observations: the dataset is empty");
  // None: an (s, a)-only dataset (Dataset::has_next_observations).
  if (next_observations.is_none()) {
    d.next_observations.resize(0, d.obs_dim());
  } else {
    d.next_observations = to_rows_f(next_observations, "next_observations", d.obs_dim());
    require(d.next_observations.rows() == n, "next_observations: expected {} rows, got {}", n,
            d.next_observations.rows());
  }
  const py::array acts = as_array(actions);
  if (acts.ndim() <= 1 && (acts.dtype().kind() == 'i' || acts.dtype().kind() == 'u' ||
                           (num_actions > 0 && acts.dtype().kind() != 'f'))) {
    d.actions = to_int32(acts, "actions");
    require(static_cast<int64_t>(d.actions.size()) == n, "actions: expected {} values, got {}", n,
            d.actions.size());
    int largest = 0;
    for (int32_t a : d.actions) largest = std::max(largest, a);
    d.action_kind = ActionKind::kDiscrete;
    d.num_actions = num_actions > 0 ? num_actions : largest + 1;
  } else {
    d.action_kind = ActionKind::kContinuous;
    d.continuous_actions = to_rows_f(acts, "actions");
    if (acts.ndim() == 1) d.continuous_actions.resize(n, 1);
    require(d.continuous_actions.rows() == n, "actions: expected {} rows, got {}", n,
            d.continuous_actions.rows());
  }
  if (rewards) {
    d.rewards = to_doubles(*rewards, "rewards");
    require(static_cast<int64_t>(d.rewards.size()) == n, "rewards: expected {} values, got {}", n,
            d.rewards.size());
  } else {
    d.rewards.assign(static_cast<std::size_t>(n), 0.0);
  }
  d.terminated = flags(terminated, n, "terminated");
  d.truncated = flags(truncated, n, "truncated");
  d.episode_starts = episode_offsets(episode_starts, d.terminated, d.truncated, n);
  // An episode that simply stops (no flag on its last transition) is truncated (data/dataset.h).
  for (int e = 0; e < d.num_episodes(); ++e) {
    const int64_t last = d.episode_end(e) - 1;
    if (!d.terminated[last] && !d.truncated[last]) d.truncated[last] = 1;
  }
  validate(d, "arrays");
  return d;
}

}  // namespace

void bind_data(py::module_& m) {
  py::class_<Dataset>(m, "Dataset",
                      "Demonstrations stored flat: transition i is (s_i, a_i, r_i, s'_i) with "
                      "Gymnasium's terminated/truncated kept apart.")
      .def_static("from_arrays", &from_arrays, py::arg("observations"), py::arg("actions"),
                  py::arg("next_observations") = py::none(), py::arg("rewards") = py::none(),
                  py::arg("terminated") = py::none(), py::arg("truncated") = py::none(),
                  py::arg("episode_starts") = py::none(), py::arg("num_actions") = 0,
                  py::arg("env_id") = "",
                  "Copies the arrays into a validated dataset. Integer actions are Discrete "
                  "(num_actions defaults to the largest + 1), float ones a Box. Episodes end "
                  "where terminated or truncated is set, or as episode_starts says; an episode "
                  "ending with neither flag is stored as truncated. next_observations None (the "
                  "default) makes an (s, a)-only dataset, which only bc, edm and random accept.")
      .def_readonly("env_id", &Dataset::env_id)
      .def_readonly("num_actions", &Dataset::num_actions)
      .def_property_readonly("obs_dim", &Dataset::obs_dim)
      .def_property_readonly("num_transitions", &Dataset::num_transitions)
      .def_property_readonly("num_episodes", &Dataset::num_episodes)
      .def_property_readonly("action_kind",
                             [](const Dataset& d) { return action_kind_name(d.action_kind); })
      .def_property_readonly("observations",
                             [](py::object self) {
                               const auto& d = self.cast<const Dataset&>();
                               return view(d.observations.data(),
                                           {d.observations.rows(), d.observations.cols()}, self);
                             })
      .def_property_readonly("has_next_observations", &Dataset::has_next_observations)
      .def_property_readonly("next_observations",
                             [](py::object self) -> py::object {
                               const auto& d = self.cast<const Dataset&>();
                               if (!d.has_next_observations()) return py::none();
                               return view(d.next_observations.data(),
                                           {d.next_observations.rows(), d.next_observations.cols()},
                                           self);
                             })
      .def_property_readonly(
          "actions",
          [](py::object self) {
            const auto& d = self.cast<const Dataset&>();
            if (d.action_kind == ActionKind::kDiscrete)
              return view(d.actions.data(), {static_cast<py::ssize_t>(d.actions.size())}, self);
            return view(d.continuous_actions.data(),
                        {d.continuous_actions.rows(), d.continuous_actions.cols()}, self);
          })
      .def_property_readonly("rewards",
                             [](py::object self) {
                               const auto& d = self.cast<const Dataset&>();
                               return view(d.rewards.data(),
                                           {static_cast<py::ssize_t>(d.rewards.size())}, self);
                             })
      .def_property_readonly("terminated",
                             [](py::object self) {
                               const auto& d = self.cast<const Dataset&>();
                               return view(d.terminated.data(),
                                           {static_cast<py::ssize_t>(d.terminated.size())}, self)
                                   .attr("astype")("bool");
                             })
      .def_property_readonly("truncated",
                             [](py::object self) {
                               const auto& d = self.cast<const Dataset&>();
                               return view(d.truncated.data(),
                                           {static_cast<py::ssize_t>(d.truncated.size())}, self)
                                   .attr("astype")("bool");
                             })
      .def_property_readonly(
          "episode_starts",
          [](py::object self) {
            const auto& d = self.cast<const Dataset&>();
            return view(d.episode_starts.data(),
                        {static_cast<py::ssize_t>(d.episode_starts.size())}, self);
          },
          "E + 1 offsets: episode e is transitions [starts[e], starts[e+1]).")
      .def("episode_returns", &Dataset::episode_returns)
      .def(
          "subset", [](const Dataset& d, const std::vector<int>& ids) { return d.subset(ids); },
          py::arg("episode_ids"))
      .def("first_n_episodes", &Dataset::first_n_episodes, py::arg("n"))
      .def(
          "save", [](const Dataset& d, const std::string& path) { save_dataset(path, d); },
          py::arg("path"), py::call_guard<py::gil_scoped_release>(),
          "Writes atomically: .h5/.hdf5 as D4RL, .csv as CSV, a path without extension as a "
          "Minari dataset directory.")
      .def("__len__", &Dataset::num_transitions)
      .def("__repr__", [](const Dataset& d) {
        return fmt::format("Dataset(env_id='{}', transitions={}, episodes={}, obs_dim={}, {})",
                           d.env_id, d.num_transitions(), d.num_episodes(), d.obs_dim(),
                           d.action_kind == ActionKind::kDiscrete
                               ? fmt::format("Discrete({})", d.num_actions)
                               : fmt::format("Box({})", d.act_dim()));
      });

  m.def(
      "load_dataset",
      [](const std::string& path, std::optional<std::string> format) {
        DatasetReadOptions options;
        if (format) options.format = parse_format(*format);
        py::gil_scoped_release release;
        return load_dataset(path, options);
      },
      py::arg("path"), py::arg("format") = py::none(),
      "Reads a D4RL .h5, a Minari dataset, a CSV file or a mimic_sepsis cohort (format: d4rl, "
      "minari, csv, mimic-sepsis; default: from the path).");

  m.def(
      "split_episodes",
      [](const Dataset& d, double train_fraction, uint64_t seed, double test_fraction) {
        Split s = split_episodes(d, {train_fraction, seed, test_fraction});
        py::dict out;
        out["train"] = std::move(s.train);
        out["validation"] = std::move(s.validation);
        out["test"] = std::move(s.test);
        out["train_episodes"] = s.train_episodes;
        out["validation_episodes"] = s.validation_episodes;
        out["test_episodes"] = s.test_episodes;
        return out;
      },
      py::arg("dataset"), py::arg("train_fraction") = 0.7, py::arg("seed") = 0,
      py::arg("test_fraction") = 0.0,
      "The pipeline's split by whole episodes: a dict of train / validation / test datasets "
      "and their episode ids.");
}

}  // namespace batchirl::python
