#include "batchirl/exp/reward_figure.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/io.h"
#include "batchirl/data/mimic_sepsis_io.h"
#include "batchirl/exp/report.h"
#include "batchirl/methods/run_reward.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Vital {
  std::string name;
  int column;
};

struct Arm {
  std::string name;
  std::vector<int32_t> actions;
};

struct Layout {
  std::vector<Vital> vitals;
  std::vector<Arm> arms;
};

// The vitals and the two arms of a dataset (by its env_id).
Layout layout_for(const Dataset& d, const std::string& where) {
  Layout l;
  if (d.env_id == "Sepsis-Sim-v2") {
    // Observation: hr, sbp, o2, glucose, abx, vaso, vent; a = 4·abx + 2·vent + vaso.
    l.vitals = {{"heart rate", 0}, {"systolic BP", 1}, {"glucose", 3}};
    Arm off{"no vasopressor", {}}, on{"vasopressor", {}};
    for (int32_t a = 0; a < d.num_actions; ++a) (a % 2 == 0 ? off : on).actions.push_back(a);
    l.arms = {off, on};
    return l;
  }
  for (const MimicSepsisTask task : {MimicSepsisTask::kVaso5, MimicSepsisTask::kFull25}) {
    if (d.env_id != "mimic-sepsis-" + enum_name(task)) continue;
    for (const bool keep : {false, true}) {
      MimicSepsisSettings s;
      s.task = task;
      s.keep_dose_features = keep;
      const std::vector<std::string> names = mimic_sepsis_feature_names(s);
      if (static_cast<Eigen::Index>(names.size()) != d.observations.cols()) continue;
      for (const auto& [label, column] :
           {std::pair{"platelets", "Platelets_count"}, std::pair{"mean BP", "MeanBP"},
            std::pair{"heart rate", "HR"}}) {
        auto it = std::find(names.begin(), names.end(), column);
        require(it != names.end(), "{}: no column {}", where, column);
        l.vitals.push_back({label, static_cast<int>(it - names.begin())});
      }
      Arm off{"no vasopressor", {}}, on{"vasopressor (high dose)", {}};
      for (int32_t a = 0; a < d.num_actions; ++a) {
        if (a % 5 == 0) off.actions.push_back(a);
        if (a % 5 == 4) on.actions.push_back(a);
      }
      l.arms = {off, on};
      return l;
    }
    fail("{}: {} observation columns fit no {} cohort", where, d.observations.cols(),
         enum_name(task));
  }
  fail("{}: env '{}': the reward figure knows Sepsis-Sim-v2 and mimic-sepsis cohorts", where,
       d.env_id);
}

std::string figure_gp(const std::vector<RewardFigurePoint>& points, const fs::path& png,
                      const fs::path& svg, const std::string& title) {
  std::vector<std::string> vitals, arms;
  for (const RewardFigurePoint& p : points) {
    if (std::find(vitals.begin(), vitals.end(), p.vital) == vitals.end()) vitals.push_back(p.vital);
    if (std::find(arms.begin(), arms.end(), p.arm) == arms.end()) arms.push_back(p.arm);
  }
  std::string s =
      "# batchirl reward-figure: Figure 4.5.2 (learned reward vs standardised vitals)\n";
  for (std::size_t v = 0; v < vitals.size(); ++v) {
    for (std::size_t a = 0; a < arms.size(); ++a) {
      s += fmt::format("# {} / {}: z reward states\n$d_{}_{} << EOD\n", vitals[v], arms[a], v, a);
      for (const RewardFigurePoint& p : points) {
        if (p.vital == vitals[v] && p.arm == arms[a]) {
          s += fmt::format("{} {} {}\n", p.z, p.reward, p.states);
        }
      }
      s += "EOD\n";
    }
  }
  // As the thesis draws it: no vasopressor dashed, vasopressor solid.
  constexpr const char* kColors[] = {"#0072B2", "#D55E00"};
  std::string body = fmt::format("set multiplot layout 1,{} title {} font ',14'\n", vitals.size(),
                                 gnuplot_quote(title));
  body +=
      "set grid xtics ytics lc rgb '#dddddd'\nset border 3\nset tics nomirror\n"
      "set ylabel 'learned reward w^T{/Symbol f}(s,a)'\nset key top left font ',10'\n";
  for (std::size_t v = 0; v < vitals.size(); ++v) {
    body += fmt::format("set title {} font ',12'\nset xlabel {}\n", gnuplot_quote(vitals[v]),
                        gnuplot_quote("standardised " + vitals[v] + " (z)"));
    body += v == 0 ? "set key\n" : "unset key\n";
    body += "plot ";
    for (std::size_t a = 0; a < arms.size(); ++a) {
      body += fmt::format(
          "{}$d_{}_{} using 1:2 with linespoints lw 2 dt {} pt 7 lc rgb '{}' title {}",
          a ? ", \\\n  " : "", v, a, a == 0 ? 2 : 1, kColors[a % 2], gnuplot_quote(arms[a]));
    }
    body += "\n";
  }
  body += "unset multiplot\n";
  const int width = std::max(860, 440 * static_cast<int>(vitals.size())), height = 420;
  return s + gnuplot_png_and_svg(body, width, height, png, svg);
}

}  // namespace

std::vector<RewardFigurePoint> reward_figure_points(const RewardFigureOptions& options) {
  const RunReward reward = load_run_reward(options.run_dir);
  const std::string data_path = options.data.empty() ? reward.data : options.data;
  require(!data_path.empty(), "reward-figure: run {} names no dataset; give --data FILE",
          options.run_dir.string());
  const Dataset d = load_dataset(data_path);
  require(d.action_kind == ActionKind::kDiscrete && d.num_actions == reward.phi->num_actions() &&
              d.observations.cols() == reward.phi->obs_dim(),
          "reward-figure: {} ({} obs, {} actions) does not fit the run's features ({} obs, {} "
          "actions)",
          data_path, d.observations.cols(), d.num_actions, reward.phi->obs_dim(),
          reward.phi->num_actions());
  const Layout layout = layout_for(d, data_path);
  const Eigen::Index n = d.observations.rows();

  // The arms' mean reward at every state of the dataset.
  std::vector<Eigen::VectorXd> arm_reward;
  RowMatrixD f;
  for (const Arm& arm : layout.arms) {
    require(!arm.actions.empty(), "reward-figure: arm '{}' has no action", arm.name);
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(n);
    for (int32_t a : arm.actions) {
      const std::vector<int32_t> actions(static_cast<std::size_t>(n), a);
      reward.phi->features(d.observations, actions, f);
      sum += f * reward.w;
    }
    arm_reward.push_back(sum / static_cast<double>(arm.actions.size()));
  }

  std::vector<RewardFigurePoint> points;
  for (const Vital& v : layout.vitals) {
    const Eigen::VectorXd x = d.observations.col(v.column).cast<double>();
    const double mean = x.mean();
    const double sd = std::sqrt((x.array() - mean).square().sum() / static_cast<double>(n));
    require(sd > 0, "reward-figure: {}: {} does not vary", data_path, v.name);
    const std::set<double> distinct(x.data(), x.data() + n);
    const bool levels = distinct.size() <= 10;
    // Group key: the level, or the 0.5-wide bin of z in [−3, 3].
    std::map<double, std::vector<Eigen::Index>> groups;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double z = (x[i] - mean) / sd;
      const double key = levels ? x[i] : std::clamp(std::floor(z / 0.5) * 0.5 + 0.25, -2.75, 2.75);
      groups[key].push_back(i);
    }
    for (const auto& [key, rows] : groups) {
      for (std::size_t a = 0; a < layout.arms.size(); ++a) {
        RewardFigurePoint p;
        p.vital = v.name;
        p.column = v.column;
        p.arm = layout.arms[a].name;
        p.states = static_cast<int64_t>(rows.size());
        double value = 0, r = 0;
        int64_t in_arm = 0;
        const std::vector<int32_t>& arm_actions = layout.arms[a].actions;
        for (Eigen::Index i : rows) {
          value += x[i];
          r += arm_reward[a][i];
          in_arm +=
              std::find(arm_actions.begin(), arm_actions.end(), d.actions[i]) != arm_actions.end();
        }
        p.recorded_share = static_cast<double>(in_arm) / static_cast<double>(rows.size());
        p.value = value / static_cast<double>(rows.size());
        p.z = levels ? (key - mean) / sd : key;
        p.reward = r / static_cast<double>(rows.size());
        points.push_back(p);
      }
    }
  }
  return points;
}

std::string reward_figure_csv(const std::vector<RewardFigurePoint>& points) {
  std::string csv = "vital,column,z,value,arm,reward,states,recorded_share\n";
  for (const RewardFigurePoint& p : points) {
    csv += fmt::format("{},{},{},{},{},{},{},{}\n", p.vital, p.column, p.z, p.value, p.arm,
                       p.reward, p.states, p.recorded_share);
  }
  return csv;
}

json write_reward_figure(const RewardFigureOptions& options) {
  const std::vector<RewardFigurePoint> points = reward_figure_points(options);
  const RunReward reward = load_run_reward(options.run_dir);
  fs::create_directories(options.out);
  write_text_atomically(options.out / "figure.csv", reward_figure_csv(points));
  json out = {{"method", reward.method},
              {"env_id", reward.env_id},
              {"points", points.size()},
              {"csv", "figure.csv"}};
  if (!gnuplot_on_path()) {
    out["note"] = "gnuplot not found on PATH: no figure (install gnuplot-nox)";
    return out;
  }
  const std::string title =
      fmt::format("Learned reward ({}, {}) vs standardised vitals", reward.method, reward.env_id);
  const GnuplotOutputs g = draw_with_gnuplot(
      options.out, "figure",
      [&](const fs::path& png, const fs::path& svg) { return figure_gp(points, png, svg, title); });
  out["png"] = "figure.png";
  out["svg"] = "figure.svg";
  out["gp"] = "figure.gp";
  if (!g.note.empty()) out["note"] = g.note;
  return out;
}

}  // namespace batchirl
