#include "batchirl/exp/report.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"

namespace batchirl {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void add_value(const json& e, const char* key, std::vector<double>& out, const fs::path& path) {
  require(e.contains(key), "{}: {}: missing", path.string(), key);
  const json& v = e.at(key);
  // Null: no normalised return when the expert is not above random, no top-k when k ≥ |A|.
  if (v.is_null()) return;
  require(v.is_number(), "{}: {}: must be a number, got {}", path.string(), key, v.dump());
  out.push_back(v.get<double>());
}

struct CellValues {
  std::vector<double> normalized, mean_return, top1, top3, value_error;
  int cells = 0;
  std::map<std::string, int> stop_reasons;
  std::vector<double> iterations;  // loop cells only
  int returned_pi0 = 0;
  int bc_cells = 0, bc_untrained = 0;
  int online_cells = 0;
  std::vector<double> online_selected_return;
  std::map<std::string, std::vector<double>> transfer_normalized;
  std::map<std::string, std::vector<double>> ope, ope_abs_error;
  std::vector<double> test_patients;
  std::map<std::string, std::vector<double>> sepsis;
  std::vector<double> time_to_goal, reached_goal;
};

// Patient cells: test_patients, and on Sepsis-Sim-v2 "sepsis" {key: number or null}.
void add_patient_values(const json& e, CellValues& g, const fs::path& path) {
  if (!e.contains("test_patients")) return;
  add_value(e, "test_patients", g.test_patients, path);
  if (!e.contains("sepsis")) return;
  const json& v = e.at("sepsis");
  require(v.is_object(), "{}: sepsis: must be an object", path.string());
  for (const std::string& key : sepsis_value_keys()) {
    if (v.contains(key)) add_value(v, key.c_str(), g.sepsis[key], path);
  }
}

// The run's result.json beside eval.json: "online_selection" marks a run that selected its
// checkpoint in the simulator (not batch). A cell without result.json (or without the key) is a
// batch one.
void add_online_selection(const fs::path& eval_path, CellValues& g) {
  const fs::path path = eval_path.parent_path() / "result.json";
  if (!fs::exists(path)) return;
  json r;
  try {
    r = json::parse(read_text_file(path));
  } catch (const json::exception& ex) {
    fail("{}: not valid JSON: {}", path.string(), ex.what());
  }
  if (!r.is_object() || !r.contains("online_selection")) return;
  const json& o = r["online_selection"];
  require(o.is_object(), "{}: online_selection: must be an object", path.string());
  ++g.online_cells;
  add_value(o, "selected_return", g.online_selected_return, path);
}

// eval.json "irl": {stop_reason, iterations, chosen}; cells recorded before it have none.
void add_irl(const json& e, CellValues& g, const fs::path& path) {
  if (!e.contains("irl")) return;
  const json& irl = e.at("irl");
  require(irl.is_object() && irl.contains("stop_reason") && irl["stop_reason"].is_string(),
          "{}: irl.stop_reason: missing or not a string", path.string());
  const std::string reason = irl["stop_reason"].get<std::string>();
  ++g.stop_reasons[reason];
  // BC's and (since session 15) TRIL's training record; cells recorded before have none.
  for (const char* key : {"bc", "tril"}) {
    if (!irl.contains(key)) continue;
    const json& rec = irl[key];
    require(rec.is_object() && rec.contains("returned_untrained") &&
                rec["returned_untrained"].is_boolean(),
            "{}: irl.{}.returned_untrained: missing or not a boolean", path.string(), key);
    ++g.bc_cells;
    g.bc_untrained += rec["returned_untrained"].get<bool>();
  }
  if (reason == "n/a") return;  // no loop: iterations and π0 do not apply
  for (const char* key : {"iterations", "chosen"}) {
    require(irl.contains(key) && irl[key].is_number_integer(),
            "{}: irl.{}: missing or not an "
            "integer",
            path.string(), key);
  }
  const int iterations = irl["iterations"].get<int>(), chosen = irl["chosen"].get<int>();
  g.iterations.push_back(iterations);
  if (chosen == 0 || iterations == 0) ++g.returned_pi0;
}

// eval.json "transfer": {kind: {normalized_return, ...}}; absent for methods without a reward.
void add_transfer(const json& e, CellValues& g, const fs::path& path) {
  if (!e.contains("transfer")) return;
  const json& t = e.at("transfer");
  require(t.is_object(), "{}: transfer: must be an object", path.string());
  for (const auto& [kind, value] : t.items()) {
    require(value.is_object(), "{}: transfer.{}: must be an object", path.string(), kind);
    std::vector<double>& out = g.transfer_normalized[kind];  // the kind exists even if null
    add_value(value, "normalized_return", out, path);
  }
}

// eval.json "ope": {estimator: {estimate, error, ...} or {error: "why"}}; [ope] grids only.
void add_ope(const json& e, CellValues& g, const fs::path& path) {
  if (!e.contains("ope")) return;
  const json& o = e.at("ope");
  require(o.is_object(), "{}: ope: must be an object", path.string());
  for (const auto& [est, value] : o.items()) {
    require(value.is_object(), "{}: ope.{}: must be an object", path.string(), est);
    std::vector<double>& out = g.ope[est];
    if (!value.contains("estimate")) continue;  // the estimator could not run here
    add_value(value, "estimate", out, path);
    if (value.contains("error") && value.at("error").is_number())
      g.ope_abs_error[est].push_back(std::abs(value.at("error").get<double>()));
  }
}

// The OPE estimators of any row, in report order.
std::vector<std::string> ope_estimators(const std::vector<ReportRow>& rows) {
  std::vector<std::string> out;
  for (const char* k : {"fqe", "wis"})
    if (std::any_of(rows.begin(), rows.end(),
                    [&](const ReportRow& r) { return r.ope.contains(k); }))
      out.push_back(k);
  return out;
}

// The transfer kinds of any row: learned, random, zero first, then any other, sorted.
std::vector<std::string> transfer_kinds(const std::vector<ReportRow>& rows) {
  std::vector<std::string> kinds;
  for (const char* k : {"learned", "random", "zero"}) {
    for (const ReportRow& r : rows) {
      if (r.transfer_normalized.contains(k)) {
        kinds.push_back(k);
        break;
      }
    }
  }
  std::map<std::string, bool> others;
  for (const ReportRow& r : rows) {
    for (const auto& [k, m] : r.transfer_normalized) {
      if (std::find(kinds.begin(), kinds.end(), k) == kinds.end()) others[k] = true;
    }
  }
  for (const auto& [k, unused] : others) kinds.push_back(k);
  return kinds;
}

std::string stop_reasons_field(const std::map<std::string, int>& reasons) {
  std::string s;
  for (const auto& [reason, count] : reasons) {
    s += fmt::format("{}{}:{}", s.empty() ? "" : ";", reason, count);
  }
  return s;
}

// A CSV string field, quoted only when it must be (so today's files stay byte for byte).
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    out += ch;
    if (ch == '"') out += '"';
  }
  return out + "\"";
}

// Position of x in the grid's order (unknown ones after, in their own sorted order).
template <typename T>
std::size_t rank_in(const std::vector<T>& order, const T& x) {
  auto it = std::find(order.begin(), order.end(), x);
  return static_cast<std::size_t>(it - order.begin());
}

std::string num(double x) {
  if (std::isnan(x)) return "nan";
  return fmt::format("{}", x);
}

// A summary.csv pair mean,se: both fields empty when no cell of the group had a value.
std::string mean_se_fields(const MeanSe& m) {
  if (m.count == 0) return ",";
  return num(m.mean) + "," + num(m.se);
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char ch : s) {
    if (ch == '\'') {
      out += "'\\''";
    } else {
      out += ch;
    }
  }
  return out + "'";
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return false;
  std::stringstream ss(path);
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) continue;
    if (::access((fs::path(dir) / program).c_str(), X_OK) == 0) return true;
  }
  return false;
}

// Colours that stay apart in print (Okabe–Ito), one per method in the grid's order.
constexpr const char* kColors[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                   "#E69F00", "#56B4E9", "#000000", "#F0E442"};
constexpr int kPoints[] = {7, 5, 9, 11, 13, 15, 1, 2};
// More series than this (a grid of variants) get one panel per method, at most kPanelColumns a
// row, instead of one legend over every series (figure_script).
constexpr std::size_t kMaxSeriesPerPanel = 8, kPanelColumns = 4;
constexpr const char* kFigureTitle =
    "Normalised return vs demonstration episodes (mean ± 1 s.e. over seeds)";

}  // namespace

const std::vector<std::string>& sepsis_value_keys() {
  static const std::vector<std::string> keys{"true_value_gamma_0.99",
                                             "true_value_gamma_1",
                                             "transfer_value_gamma_0.99",
                                             "transfer_value_gamma_1",
                                             "random_w_transfer_value_gamma_0.99",
                                             "random_w_transfer_value_gamma_1",
                                             "transfer_death",
                                             "transfer_discharge",
                                             "clinician_true_value_gamma_0.99",
                                             "clinician_true_value_gamma_1",
                                             "optimal_true_value_gamma_0.99",
                                             "optimal_true_value_gamma_1",
                                             "random_true_value_gamma_0.99",
                                             "random_true_value_gamma_1"};
  return keys;
}

MeanSe mean_se(const std::vector<double>& values) {
  MeanSe m;
  m.count = static_cast<int>(values.size());
  if (values.empty()) {
    m.mean = m.se = std::numeric_limits<double>::quiet_NaN();
    return m;
  }
  double sum = 0;
  for (double v : values) sum += v;
  m.mean = sum / m.count;
  if (m.count > 1) {
    double sq = 0;
    for (double v : values) sq += (v - m.mean) * (v - m.mean);
    m.se = std::sqrt(sq / (m.count - 1)) / std::sqrt(static_cast<double>(m.count));
  }
  return m;
}

std::vector<ReportRow> aggregate_runs(const fs::path& dir) {
  require(fs::is_directory(dir), "report: {}: not a directory", dir.string());
  std::vector<std::string> env_order, method_order, variant_order{""};
  const fs::path exp_path = dir / "experiment.json";
  if (fs::exists(exp_path)) {
    try {
      json e = json::parse(read_text_file(exp_path));
      env_order = e.value("envs", env_order);
      method_order = e.value("methods", method_order);
      const json variants = e.value("variants", json::object());
      for (const auto& [name, unused] : variants.items()) {
        variant_order.push_back(name);  // by name, as the grid expands them
      }
    } catch (const json::exception& ex) {
      fail("{}: not valid JSON: {}", exp_path.string(), ex.what());
    }
  }

  std::map<std::tuple<std::string, int, std::string, std::string>, CellValues> groups;
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it) {
    const std::string name = it->path().filename().string();
    // Temporary cell directories (".seed-k.partial.pid") and the demonstration cache hold no
    // finished cell.
    if (it->is_directory() && (name.starts_with(".") || (it.depth() == 0 && name == "demos"))) {
      it.disable_recursion_pending();
      continue;
    }
    if (name == "eval.json" && it->path().parent_path().filename().string().starts_with("seed-")) {
      files.push_back(it->path());
    }
  }
  std::sort(files.begin(), files.end());  // directory order is unspecified; sums are not exact
  for (const fs::path& path : files) {
    json e;
    try {
      e = json::parse(read_text_file(path));
    } catch (const json::exception& ex) {
      fail("{}: not valid JSON: {}", path.string(), ex.what());
    }
    require(e.is_object() && e.contains("env") && e["env"].is_string() && e.contains("n") &&
                e["n"].is_number_integer() && e.contains("method") && e["method"].is_string(),
            "{}: needs env, n and method", path.string());
    require(!e.contains("variant") || e["variant"].is_string(), "{}: variant: must be a string",
            path.string());
    CellValues& g = groups[{e["env"].get<std::string>(), e["n"].get<int>(),
                            e["method"].get<std::string>(), e.value("variant", "")}];
    ++g.cells;
    add_value(e, "normalized_return", g.normalized, path);
    add_value(e, "mean_return", g.mean_return, path);
    // Held-out expert episodes are the grid's test set: test_top<k> (cells written before the
    // label existed say top<k>).
    add_value(e, e.contains("test_top1") ? "test_top1" : "top1", g.top1, path);
    add_value(e, e.contains("test_top3") ? "test_top3" : "top3", g.top3, path);
    add_irl(e, g, path);
    add_online_selection(path, g);
    add_transfer(e, g, path);
    add_ope(e, g, path);
    // Value error (Definition 2) at the run's γ; cells written before it existed have none.
    if (e.contains("value_error")) add_value(e, "value_error", g.value_error, path);
    add_patient_values(e, g, path);
    if (e.contains("time_to_goal")) {
      require(e["time_to_goal"].is_object(), "{}: time_to_goal: must be an object", path.string());
      add_value(e["time_to_goal"], "normalized", g.time_to_goal, path);
      add_value(e["time_to_goal"], "reached_fraction", g.reached_goal, path);
    }
  }

  std::vector<ReportRow> rows;
  for (const auto& [key, g] : groups) {
    ReportRow r;
    std::tie(r.env, r.n, r.method, r.variant) = key;
    r.cells = g.cells;
    r.normalized = mean_se(g.normalized);
    r.mean_return = mean_se(g.mean_return);
    r.top1 = mean_se(g.top1);
    r.top3 = mean_se(g.top3);
    r.stop_reasons = g.stop_reasons;
    r.loop_cells = static_cast<int>(g.iterations.size());
    r.iterations = mean_se(g.iterations);
    r.returned_pi0 = g.returned_pi0;
    r.bc_cells = g.bc_cells;
    r.bc_untrained = g.bc_untrained;
    r.online_cells = g.online_cells;
    r.online_selected_return = mean_se(g.online_selected_return);
    r.value_error = mean_se(g.value_error);
    for (const auto& [kind, values] : g.transfer_normalized) {
      r.transfer_normalized[kind] = mean_se(values);
    }
    for (const auto& [est, values] : g.ope) r.ope[est] = mean_se(values);
    for (const auto& [est, values] : g.ope_abs_error) r.ope_abs_error[est] = mean_se(values);
    r.test_patients = mean_se(g.test_patients);
    for (const auto& [key, values] : g.sepsis) r.sepsis[key] = mean_se(values);
    r.time_to_goal = mean_se(g.time_to_goal);
    r.reached_goal = mean_se(g.reached_goal);
    rows.push_back(r);
  }
  // Methods and variants missing from experiment.json go after the listed ones, sorted.
  std::vector<std::string> methods = method_order, variants = variant_order;
  for (const ReportRow& r : rows) {
    if (std::find(methods.begin(), methods.end(), r.method) == methods.end()) {
      methods.push_back(r.method);  // deterministic: the order of the sorted groups
    }
    if (std::find(variants.begin(), variants.end(), r.variant) == variants.end()) {
      variants.push_back(r.variant);
    }
  }
  for (ReportRow& r : rows) {
    r.method_rank = static_cast<int>(rank_in(methods, r.method) * variants.size() +
                                     rank_in(variants, r.variant));
  }
  // The map's order is sorted; keep it as the tie-break inside the grid's order.
  std::stable_sort(rows.begin(), rows.end(), [&](const ReportRow& a, const ReportRow& b) {
    return std::make_tuple(rank_in(env_order, a.env), a.n, a.method_rank) <
           std::make_tuple(rank_in(env_order, b.env), b.n, b.method_rank);
  });
  return rows;
}

std::string gnuplot_quote(const std::string& s) {
  std::string out = "'";
  for (char ch : s) {
    out += ch;
    if (ch == '\'') out += '\'';
  }
  return out + "'";
}

std::string gnuplot_png_and_svg(const std::string& body, int width, int height, const fs::path& png,
                                const fs::path& svg) {
  return fmt::format("set terminal pngcairo size {},{} enhanced font 'DejaVu Sans,11'\n", width,
                     height) +
         fmt::format("set output {}\n", gnuplot_quote(png.string())) + body + "set output\n" +
         fmt::format(
             "set terminal svg size {},{} enhanced font 'DejaVu Sans,11' background 'white'\n",
             width, height) +
         fmt::format("set output {}\n", gnuplot_quote(svg.string())) + body + "set output\n";
}

std::string summary_csv(const std::vector<ReportRow>& rows) {
  const std::vector<std::string> kinds = transfer_kinds(rows);
  std::string csv =
      "env,n,method,cells,normalized_mean,normalized_se,return_mean,return_se,test_top1_mean,test_"
      "top1_se,"
      "test_top3_mean,test_top3_se,variant,stop_reasons,mean_iterations,returned_pi0";
  for (const std::string& k : kinds) {
    csv += fmt::format(",transfer_{}_normalized_mean,transfer_{}_normalized_se", k, k);
  }
  csv += ",value_error_mean,value_error_se";
  // OPE columns only in [ope] grids, so other grids' files stay as they were.
  const std::vector<std::string> estimators = ope_estimators(rows);
  for (const std::string& k : estimators)
    csv +=
        fmt::format(",ope_{}_mean,ope_{}_se,ope_{}_abs_error_mean,ope_{}_abs_error_se", k, k, k, k);
  // Patient columns only where there are patient cells, so other grids' files stay as they were.
  const bool patients = std::any_of(rows.begin(), rows.end(),
                                    [](const ReportRow& r) { return r.test_patients.count > 0; });
  if (patients) {
    csv += ",test_patients_mean";
    for (const std::string& k : sepsis_value_keys()) {
      csv += fmt::format(",sepsis_{}_mean,sepsis_{}_se", k, k);
    }
  }
  // Time to goal only where there are navigation cells, likewise.
  const bool navigation = std::any_of(rows.begin(), rows.end(),
                                      [](const ReportRow& r) { return r.time_to_goal.count > 0; });
  if (navigation) csv += ",time_to_goal_mean,time_to_goal_se";
  // Online-selection columns only where a cell used it (not batch), likewise.
  const bool online =
      std::any_of(rows.begin(), rows.end(), [](const ReportRow& r) { return r.online_cells > 0; });
  if (online)
    csv += ",online_selection_cells,online_selected_return_mean,online_selected_return_se";
  csv += "\n";
  for (const ReportRow& r : rows) {
    csv += fmt::format("{},{},{},{},{},{},{},{}", csv_field(r.env), r.n, csv_field(r.method),
                       r.cells, mean_se_fields(r.normalized), mean_se_fields(r.mean_return),
                       mean_se_fields(r.top1), mean_se_fields(r.top3));
    csv +=
        fmt::format(",{},{},", csv_field(r.variant), csv_field(stop_reasons_field(r.stop_reasons)));
    csv += r.loop_cells > 0 ? fmt::format("{},{}", num(r.iterations.mean), r.returned_pi0) : ",";
    for (const std::string& k : kinds) {
      auto it = r.transfer_normalized.find(k);
      csv += ',';
      csv += it == r.transfer_normalized.end() ? std::string(",") : mean_se_fields(it->second);
    }
    csv += "," + mean_se_fields(r.value_error);
    for (const std::string& k : estimators) {
      auto it = r.ope.find(k);
      csv += ',';
      csv += it == r.ope.end() ? std::string(",") : mean_se_fields(it->second);
      auto jt = r.ope_abs_error.find(k);
      csv += ',';
      csv += jt == r.ope_abs_error.end() ? std::string(",") : mean_se_fields(jt->second);
    }
    if (patients) {
      csv += "," + (r.test_patients.count > 0 ? num(r.test_patients.mean) : std::string());
      for (const std::string& k : sepsis_value_keys()) {
        auto it = r.sepsis.find(k);
        csv += ",";
        csv += it == r.sepsis.end() ? std::string(",") : mean_se_fields(it->second);
      }
    }
    if (navigation) csv += "," + mean_se_fields(r.time_to_goal);
    if (online)
      csv += fmt::format(",{},{}", r.online_cells, mean_se_fields(r.online_selected_return));
    csv += "\n";
  }
  return csv;
}

std::string summary_markdown(const std::vector<ReportRow>& rows, const std::string& title) {
  const std::vector<std::string> kinds = transfer_kinds(rows);
  const bool any_variant =
      std::any_of(rows.begin(), rows.end(), [](const ReportRow& r) { return !r.variant.empty(); });
  auto cell = [](const MeanSe& m) {
    return m.count == 0 ? std::string("n/a") : fmt::format("{:.3f} ± {:.3f}", m.mean, m.se);
  };
  // Markdown table cells: a '|' inside one would split it.
  auto text = [](std::string s) {
    for (std::size_t p = 0; (p = s.find('|', p)) != std::string::npos; p += 2)
      s.replace(p, 1, "\\|");
    return s;
  };
  std::string md = fmt::format("# {}\n\n", title);
  md +=
      "Mean ± one standard error over the seeds of each group (cells: how many). Normalised return "
      "= (R − R_random) / (R_expert − R_random) on the same start states. Stop reasons, mean "
      "iterations and returned π0 (chosen policy 0, or no iteration) are the batch-IRL loop's, "
      "from each cell's eval.json; n/a for methods without a loop.";
  if (!kinds.empty()) {
    md +=
        " Transfer: normalised true return of an online DQN trained in the simulator on the reward "
        "alone (learned: the run's wᵀφ; random: a random unit w, same φ; zero: a constant reward).";
  }
  const bool bc_rows =
      std::any_of(rows.begin(), rows.end(), [](const ReportRow& r) { return r.bc_cells > 0; });
  if (bc_rows) {
    md +=
        " Untrained: BC or TRIL cells that returned the untrained network (no validation "
        "evaluation, or k-fold's mean, beat the initialisation), of those that record it.";
  }
  const bool online_rows =
      std::any_of(rows.begin(), rows.end(), [](const ReportRow& r) { return r.online_cells > 0; });
  if (online_rows) {
    md +=
        " Online selection: cells that chose their checkpoint by returns in the simulator "
        "([online_selection], NOT batch), and the mean of the best return that selection saw (what "
        "IQ-Learn's reference reports), beside the held-out return of the same checkpoints.";
  }
  md += "\n\n| env | n | method |";
  std::string rule = "|---|---|---|";
  if (any_variant) {
    md += " variant |";
    rule += "---|";
  }
  md +=
      " cells | normalised return | top-1 | top-3 | stop reasons | mean iterations | returned π0 |";
  rule += "---|---|---|---|---|---|---|";
  if (bc_rows) {
    md += " untrained |";
    rule += "---|";
  }
  if (online_rows) {
    md += " online selection (not batch) |";
    rule += "---|";
  }
  for (const std::string& k : kinds) {
    md += fmt::format(" transfer {} |", k);
    rule += "---|";
  }
  // Sepsis-Sim-v2 patient cells: the exact values (table.md has them all, γ 1 included).
  const bool sepsis = std::any_of(rows.begin(), rows.end(), [](const ReportRow& r) {
    return r.sepsis.contains("true_value_gamma_0.99");
  });
  const std::vector<std::pair<std::string, std::string>> sepsis_columns{
      {"true value γ 0.99", "true_value_gamma_0.99"},
      {"transfer value γ 0.99", "transfer_value_gamma_0.99"},
      {"random-w transfer γ 0.99", "random_w_transfer_value_gamma_0.99"}};
  if (sepsis) {
    for (const auto& [label, key] : sepsis_columns) {
      md += fmt::format(" {} |", label);
      rule += "---|";
    }
  }
  const bool navigation = std::any_of(rows.begin(), rows.end(),
                                      [](const ReportRow& r) { return r.time_to_goal.count > 0; });
  if (navigation) {
    md += " time to goal |";
    rule += "---|";
  }
  md += "\n" + rule + "\n";
  for (const ReportRow& r : rows) {
    md += fmt::format("| {} | {} | {} |", text(r.env), r.n, text(r.method));
    if (any_variant) md += fmt::format(" {} |", r.variant.empty() ? "—" : text(r.variant));
    std::string reasons;
    for (const auto& [reason, count] : r.stop_reasons) {
      reasons += fmt::format("{}{}: {}", reasons.empty() ? "" : ", ", text(reason), count);
    }
    md += fmt::format(" {} | {} | {} | {} | {} |", r.cells, cell(r.normalized), cell(r.top1),
                      cell(r.top3), reasons.empty() ? "n/a" : reasons);
    md += r.loop_cells > 0
              ? fmt::format(" {:.2f} | {}/{} |", r.iterations.mean, r.returned_pi0, r.loop_cells)
              : std::string(" n/a | n/a |");
    if (bc_rows) {
      md += r.bc_cells > 0 ? fmt::format(" {}/{} |", r.bc_untrained, r.bc_cells)
                           : std::string(" n/a |");
    }
    if (online_rows) {
      md += r.online_cells > 0
                ? fmt::format(" {}/{}, selection return {:.1f} ± {:.1f} |", r.online_cells, r.cells,
                              r.online_selected_return.mean, r.online_selected_return.se)
                : std::string(" no |");
    }
    for (const std::string& k : kinds) {
      auto it = r.transfer_normalized.find(k);
      md += ' ';
      md += it == r.transfer_normalized.end() ? std::string("n/a") : cell(it->second);
      md += " |";
    }
    if (sepsis) {
      for (const auto& [label, key] : sepsis_columns) {
        auto it = r.sepsis.find(key);
        md += ' ';
        md += it == r.sepsis.end() ? std::string("n/a") : cell(it->second);
        md += " |";
      }
    }
    if (navigation) md += " " + cell(r.time_to_goal) + " |";
    md += "\n";
  }
  return md;
}

std::string table_5_4_1_markdown(const std::vector<ReportRow>& rows) {
  // Thesis Table 5.4.1 (mean ± one standard error over 5 trials), by env id.
  const std::map<std::string, std::pair<std::string, std::string>> thesis{
      {"HypercubeNav-d5-v0", {"1.11 ± 0.03", "1.29 ± 0.13"}},
      {"HypercubeNav-d50-v0", {"1.17 ± 0.05", "1.34 ± 0.17"}},
      {"HypercubeNav-d500-v0", {"1.36 ± 0.04", "1.55 ± 0.22"}},
      {"HypercubeNav-d50-Noise0.01-v0", {"1.15 ± 0.05", "1.32 ± 0.17"}},
      {"HypercubeNav-d50-Noise1-v0", {"2.93 ± 0.16", "3.95 ± 1.30"}},
      {"HypercubeNav-d5-Nuisance-v0", {"1.27 ± 0.05", "1.42 ± 0.16"}}};
  std::vector<const ReportRow*> nav;
  for (const ReportRow& r : rows) {
    if (r.time_to_goal.count > 0) nav.push_back(&r);
  }
  if (nav.empty()) return "";
  std::string md = "# Table 5.4.1: normalised time to goal on the navigation task\n\n";
  md +=
      "Mean steps to the goal (the time limit, 100, where never reached) over the expert's on the "
      "same start states, mean ± one standard error over the trials; 1 = the expert's time. Each "
      "policy acts greedily, the hand-crafted expert on the true state. Thesis: its Table 5.4.1 "
      "(GMMIL / BC), whose geometry, demonstration count and step size it does not give "
      "(env/hypercube_nav.h says what batchirl chose).\n\n";
  md +=
      "| env | n | method | trials | time to goal | reached | thesis "
      "|\n|---|---|---|---|---|---|---|\n";
  for (const ReportRow* r : nav) {
    auto it = thesis.find(r->env);
    std::string quoted = "—";
    if (it != thesis.end()) {
      if (r->method == "gmmil") quoted = it->second.first;
      if (r->method == "bc") quoted = it->second.second;
    }
    md += fmt::format("| {} | {} | {} | {} | {:.3f} ± {:.3f} | {:.0f} % | {} |\n", r->env, r->n,
                      r->series(), r->time_to_goal.count, r->time_to_goal.mean, r->time_to_goal.se,
                      100 * r->reached_goal.mean, quoted);
  }
  return md;
}

std::string table_4_5_2_markdown(const std::vector<ReportRow>& rows) {
  std::vector<const ReportRow*> patient_rows;
  for (const ReportRow& r : rows) {
    if (r.test_patients.count > 0) patient_rows.push_back(&r);
  }
  if (patient_rows.empty()) return "";
  // Thesis Table 4.5.2 (MIMIC-III, 5 vasopressor bins): top-1 and top-3 in %.
  const std::map<std::string, std::pair<int, int>> thesis{
      {"tril+dsfn", {79, 90}}, {"lstd-mu", {39, 69}}, {"scirl", {36, 61}},
      {"random", {20, 49}},    {"tril", {80, 91}},    {"bc", {29, 58}}};
  // Mean ± sample standard deviation over the trials (se·√count), in %.
  auto pct = [](const MeanSe& m) {
    if (m.count == 0) return std::string("n/a");
    return fmt::format("{:.1f} ± {:.1f}", 100 * m.mean, 100 * m.se * std::sqrt(m.count));
  };
  auto value = [](const ReportRow& r, const std::string& key) {
    auto it = r.sepsis.find(key);
    if (it == r.sepsis.end() || it->second.count == 0) return std::string("n/a");
    return fmt::format("{:.3f} ± {:.3f}", it->second.mean,
                       it->second.se * std::sqrt(it->second.count));
  };
  std::string md = "# Table 4.5.2: clinician action matching on test patients\n\n";
  md +=
      "Top-1 / top-3: share of the test patients' transitions whose recorded action is among the "
      "policy's 1 / 3 best (ties share credit), in %, mean ± sample standard deviation over the "
      "trials; the test patients are held out of each trial's cohort before training and never "
      "reach training, early stopping or policy selection. Thesis: its Table 4.5.2 on MIMIC-III "
      "(5 vasopressor bins, where a uniform policy scores 20 / 60 %). On Sepsis-Sim-v2 (8 actions: "
      "a uniform policy scores 12.5 / 37.5 %) the truth is known: true value = the exact expected "
      "return of the returned policy (20 steps, γ 0.99 / γ 1); transfer = value iteration on the "
      "learned reward wᵀφ alone in the true MDP, then the exact true value of its greedy policy; "
      "random w = the same for a random unit w on the same φ (the control). Mean ± standard "
      "deviation over the trials; n/a where a method learns no reward or there is no simulator.\n";
  for (const std::string& env : [&] {
         std::vector<std::string> envs;
         for (const ReportRow* r : patient_rows) {
           if (std::find(envs.begin(), envs.end(), r->env) == envs.end()) envs.push_back(r->env);
         }
         return envs;
       }()) {
    const ReportRow* first = nullptr;
    for (const ReportRow* r : patient_rows) {
      if (r->env == env && first == nullptr) first = r;
    }
    md += fmt::format("\n## {} ({} patients per trial, {:.0f} of them test patients)\n\n", env,
                      first->n, first->test_patients.mean);
    md +=
        "| method | trials | top-1 % | top-3 % | thesis top-1 / top-3 % | true value γ 0.99 | true "
        "value γ 1 | transfer γ 0.99 | transfer γ 1 | random-w transfer γ 0.99 | random-w transfer "
        "γ 1 |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const ReportRow* r : patient_rows) {
      if (r->env != env) continue;
      auto t = thesis.find(r->method);
      const std::string thesis_cell =
          t == thesis.end() || !r->variant.empty()
              ? std::string("—")
              : fmt::format("{} / {}", t->second.first, t->second.second);
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", r->series(),
                        r->cells, pct(r->top1), pct(r->top3), thesis_cell,
                        value(*r, "true_value_gamma_0.99"), value(*r, "true_value_gamma_1"),
                        value(*r, "transfer_value_gamma_0.99"), value(*r, "transfer_value_gamma_1"),
                        value(*r, "random_w_transfer_value_gamma_0.99"),
                        value(*r, "random_w_transfer_value_gamma_1"));
    }
    if (first->sepsis.contains("clinician_true_value_gamma_0.99")) {
      md += "\nReference policies (exact true value, γ 0.99 / γ 1):";
      for (const auto& [label, prefix] :
           {std::pair{"clinician (behaviour, sees diabetes)", "clinician_"},
            std::pair{"optimal (full information)", "optimal_"},
            std::pair{"uniform random", "random_"}}) {
        md += fmt::format(" {} {} / {};", label,
                          value(*first, std::string(prefix) + "true_value_gamma_0.99"),
                          value(*first, std::string(prefix) + "true_value_gamma_1"));
      }
      md.back() = '.';
      md += "\n";
    }
  }
  return md;
}

std::string figure_script(const std::vector<ReportRow>& rows, const fs::path& png_path,
                          const fs::path& svg_path, const std::string& title) {
  std::vector<std::string> envs, methods;
  int n_min = std::numeric_limits<int>::max(), n_max = 0;
  double y_lo = 0.0, y_hi = 1.0;  // always show random (0) and expert (1)
  for (const ReportRow& r : rows) {
    if (std::find(envs.begin(), envs.end(), r.env) == envs.end()) envs.push_back(r.env);
    if (r.normalized.count == 0) continue;
    n_min = std::min(n_min, r.n);
    n_max = std::max(n_max, r.n);
    y_lo = std::min(y_lo, r.normalized.mean - r.normalized.se);
    y_hi = std::max(y_hi, r.normalized.mean + r.normalized.se);
  }
  std::vector<const ReportRow*> by_rank;
  for (const ReportRow& r : rows) by_rank.push_back(&r);
  std::stable_sort(by_rank.begin(), by_rank.end(), [](const ReportRow* a, const ReportRow* b) {
    return a->method_rank < b->method_rank;
  });
  for (const ReportRow* r : by_rank) {
    if (std::find(methods.begin(), methods.end(), r->series()) == methods.end()) {
      methods.push_back(r->series());
    }
  }
  require(!envs.empty(), "report: nothing to plot");
  if (n_max == 0) n_min = n_max = 1;
  const double pad = 0.08 * (y_hi - y_lo);

  std::string s = "# batchirl report: Figure 4.5.1 (normalised return vs demonstration episodes)\n";
  // Data blocks, one per (env, method): n, mean, standard error.
  for (std::size_t e = 0; e < envs.size(); ++e) {
    for (std::size_t m = 0; m < methods.size(); ++m) {
      s += fmt::format("# {} / {}: n normalized_mean normalized_se\n$d_{}_{} << EOD\n", envs[e],
                       methods[m], e, m);
      for (const ReportRow& r : rows) {
        if (r.env == envs[e] && r.series() == methods[m] && r.normalized.count > 0) {
          s += fmt::format("{} {} {}\n", r.n, num(r.normalized.mean), num(r.normalized.se));
        }
      }
      s += "EOD\n";
    }
  }
  // Tics at the grid's sizes, written plainly (1, 10, 100, 1000 in the thesis).
  std::vector<int> sizes;
  for (const ReportRow& r : rows) {
    if (std::find(sizes.begin(), sizes.end(), r.n) == sizes.end()) sizes.push_back(r.n);
  }
  std::sort(sizes.begin(), sizes.end());
  std::string axes =
      "set logscale x 10\nset grid xtics ytics lc rgb '#dddddd'\nset border 3\nset tics nomirror\n"
      "set xlabel 'demonstration episodes'\nset ylabel 'normalised return'\n";
  axes += "set xtics (";
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    axes += fmt::format("{}'{}' {}", i ? ", " : "", sizes[i], sizes[i]);
  }
  axes += ")\nset mxtics 10\n";
  axes += fmt::format("set xrange [{}:{}]\nset yrange [{}:{}]\n", n_min / 1.8, n_max * 1.8,
                      y_lo - pad, y_hi + pad);
  // One curve of series m, the k-th of a panel's `in_panel`. The series of a panel are drawn
  // slightly apart along x (a factor ≤ 1.15 either side) so that error bars at the same size do
  // not hide each other.
  auto curve = [&](std::size_t e, std::size_t m, std::size_t k, std::size_t in_panel,
                   const std::string& label) {
    const double t =
        in_panel < 2 ? 0.0 : static_cast<double>(k) / static_cast<double>(in_panel - 1) - 0.5;
    return fmt::format(
        ", \\\n  $d_{}_{} using ($1*{}):2:3 with yerrorlines lw 2 pt {} ps 1.1 lc rgb '{}' "
        "title {} noenhanced",  // verbatim: '@' (method@variant) and '_' are markup when enhanced
        e, m, in_panel < 2 ? 1.0 : std::pow(1.3, t), kPoints[k % 8], kColors[k % 8],
        gnuplot_quote(label));
  };
  std::string body;
  int width = 0, height = 0;
  if (methods.size() <= kMaxSeriesPerPanel) {
    // One panel per env, every series in it.
    const int panel_w = 520, panel_h = 460;
    width = std::max(860, panel_w * static_cast<int>(envs.size()));
    height = panel_h + 40;
    body += fmt::format("set multiplot layout 1,{} title {} font ',15'\n", envs.size(),
                        gnuplot_quote(title));
    body += axes;
    for (std::size_t e = 0; e < envs.size(); ++e) {
      body += fmt::format("set title {} font ',13'\n", gnuplot_quote(envs[e]));
      // One legend, in the second panel (the first when there is one), at mid height on the
      // right: methods cluster near 1 (expert) or 0 (random), so that band is usually free.
      const std::size_t key_panel = envs.size() > 1 ? 1 : 0;
      body += e == key_panel ? "set key center right box opaque font ',10' spacing 1.1\n"
                             : "unset key\n";
      body +=
          "plot 1 with lines dt 2 lc rgb '#888888' title 'expert', "
          "0 with lines dt 3 lc rgb '#888888' title 'random policy'";
      for (std::size_t m = 0; m < methods.size(); ++m)
        body += curve(e, m, m, methods.size(), methods[m]);
      body += "\n";
    }
  } else {
    // Too many series for one legend (a grid of variants): one panel per (env, method), that
    // method's variants in it, methods in the grid's order, at most kPanelColumns a row.
    std::vector<std::string> groups;
    std::vector<std::vector<std::size_t>> members;
    for (std::size_t m = 0; m < methods.size(); ++m) {
      const std::string base = methods[m].substr(0, methods[m].find('@'));
      auto it = std::find(groups.begin(), groups.end(), base);
      if (it == groups.end()) {
        groups.push_back(base);
        members.emplace_back();
        it = groups.end() - 1;
      }
      members[static_cast<std::size_t>(it - groups.begin())].push_back(m);
    }
    const std::size_t cols = std::min(groups.size(), kPanelColumns);
    const std::size_t rows_per_env = (groups.size() + cols - 1) / cols;
    const int panel_w = 400, panel_h = 340;
    width = panel_w * static_cast<int>(cols);
    height = panel_h * static_cast<int>(rows_per_env * envs.size()) + 50;
    body += fmt::format("set multiplot layout {},{} rowsfirst title {} font ',15'\n",
                        rows_per_env * envs.size(), cols,
                        gnuplot_quote(title + " (dashed: expert, dotted: random policy)"));
    body += axes;
    // Bottom right: by the largest sizes most series are near the expert, so it is usually free.
    body += "set key bottom right box opaque font ',8' spacing 0.9 samplen 1.5\n";
    for (std::size_t e = 0; e < envs.size(); ++e) {
      for (std::size_t g = 0; g < rows_per_env * cols; ++g) {
        if (g >= groups.size()) {
          body += "set multiplot next\n";
          continue;
        }
        body +=
            fmt::format("set title {} font ',12' noenhanced\n",
                        gnuplot_quote(envs.size() > 1 ? envs[e] + ": " + groups[g] : groups[g]));
        body +=
            "plot 1 with lines dt 2 lc rgb '#888888' notitle, "
            "0 with lines dt 3 lc rgb '#888888' notitle";
        // The panel's title names the method, so each curve is named by its variant alone; a cell
        // without a variant ran the method's defaults (for TRIL+DSFN, the thesis's caps).
        for (std::size_t k = 0; k < members[g].size(); ++k) {
          const std::string& series = methods[members[g][k]];
          const std::size_t at = series.find('@');
          body +=
              curve(e, members[g][k], k, members[g].size(),
                    at == std::string::npos ? std::string("(defaults)") : series.substr(at + 1));
        }
        body += "\n";
      }
    }
  }
  body += "unset multiplot\n";
  return s + gnuplot_png_and_svg(body, width, height, png_path, svg_path);
}

ReportResult write_report(const fs::path& dir) {
  ReportResult result;
  result.rows = aggregate_runs(dir);
  require(!result.rows.empty(), "report: {}: no eval.json found (not a grid output directory?)",
          dir.string());
  result.csv = dir / "summary.csv";
  write_text_atomically(result.csv, summary_csv(result.rows));
  result.md = dir / "summary.md";
  write_text_atomically(result.md, summary_markdown(result.rows, "Grid summary"));
  const std::string table = table_4_5_2_markdown(result.rows);
  if (!table.empty()) write_text_atomically(dir / "table.md", table);
  const std::string nav_table = table_5_4_1_markdown(result.rows);
  if (!nav_table.empty()) write_text_atomically(dir / "table-5-4-1.md", nav_table);

  if (std::none_of(result.rows.begin(), result.rows.end(),
                   [](const ReportRow& r) { return r.normalized.count > 0; })) {
    // Patient grids (exact values, no rollouts) have no normalised return to draw.
    result.note = "no normalised returns (no simulator rollouts): no figure";
    return result;
  }
  if (!on_path("gnuplot")) {
    result.note = "gnuplot not found on PATH: no figure (install gnuplot-nox)";
    return result;
  }
  const GnuplotOutputs g =
      draw_with_gnuplot(dir, "figure", [&](const fs::path& png, const fs::path& svg) {
        return figure_script(result.rows, png, svg, kFigureTitle);
      });
  result.png = g.png;
  result.svg = g.svg;
  result.note = g.note;
  return result;
}

bool gnuplot_on_path() { return on_path("gnuplot"); }

GnuplotOutputs draw_with_gnuplot(
    const fs::path& dir, const std::string& stem,
    const std::function<std::string(const fs::path&, const fs::path&)>& script_for) {
  GnuplotOutputs result;
  // gnuplot writes into temporary names; both are renamed only once it succeeded.
  const std::string tag = fmt::format(".tmp.{}", static_cast<long>(::getpid()));
  const fs::path png = dir / (stem + ".png"), svg = dir / (stem + ".svg");
  fs::path png_tmp = png, svg_tmp = svg;
  png_tmp += tag;
  svg_tmp += tag;
  const fs::path script = dir / (stem + ".gp");
  // The kept script names the final files beside it (run it from the output directory), so that
  // it carries no machine paths; the run uses the temporary ones.
  write_text_atomically(script, script_for(png.filename(), svg.filename()));
  const std::string run_text = script_for(png_tmp, svg_tmp);
  fs::path run_script = script;
  run_script += tag;
  write_text_atomically(run_script, run_text);
  const std::string command = "gnuplot " + shell_quote(run_script.string()) + " 2>&1";
  std::fflush(stdout);
  std::fflush(stderr);
  FILE* pipe = ::popen(command.c_str(), "r");
  require(pipe != nullptr, "report: cannot start gnuplot");
  std::string output;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) output += buffer;
  const int status = ::pclose(pipe);
  std::error_code ec;
  fs::remove(run_script, ec);
  const bool ok = status == 0 && fs::exists(png_tmp) && fs::file_size(png_tmp) > 0 &&
                  fs::exists(svg_tmp) && fs::file_size(svg_tmp) > 0;
  if (!ok) {
    fs::remove(png_tmp, ec);
    fs::remove(svg_tmp, ec);
    std::string first_line = output.substr(0, output.find('\n'));
    fail("report: gnuplot failed on {} (status {}): {}", script.string(), status,
         first_line.empty() ? "no output" : first_line);
  }
  fs::rename(png_tmp, png);
  fs::rename(svg_tmp, svg);
  result.png = png;
  result.svg = svg;
  if (!output.empty()) result.note = "gnuplot: " + output.substr(0, output.find('\n'));
  return result;
}

}  // namespace batchirl
