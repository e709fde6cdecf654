// Experiment grids: parsing and its errors, expansion, cells, the process pool, and the committed
// experiments/smoke.toml end to end through the CLI (resumability, report numbers against a hand
// computation, the figure files, and an MPI run with 2 ranks against a local run).
#include "batchirl/exp/experiment.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/data/io.h"
#include "batchirl/data/test_util.h"
#include "batchirl/env/env.h"
#include "batchirl/eval/collect.h"
#include "batchirl/exp/cluster.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/exp/process_pool.h"
#include "batchirl/exp/report.h"
#include "batchirl/exp/test_util.h"
#include "batchirl/methods/method.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kRepo = fs::path(BATCHIRL_TEST_DATA).parent_path().parent_path();

using exp_test::fresh_dir;

json base_grid() {
  return {{"envs", {"CartPole-v0", "Acrobot-v1"}},
          {"sizes", {1, 10}},
          {"methods", {"tril", "bc", "tril+dsfn"}},
          {"seeds", {3, 4}}};
}

using exp_test::parse_error;

TEST(ExperimentGrid, ExpandsEnvSizeMethodSeedInOrder) {
  json j = base_grid();
  j["irl"] = {{"tril", {{"max_iterations", 123}}}, {"al", {{"max_iterations", 2}}}};
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  const std::vector<Cell> cells = expand_grid(c);
  ASSERT_EQ(cells.size(), 2u * 2u * 3u * 2u);
  for (std::size_t i = 0; i < cells.size(); ++i) EXPECT_EQ(cells[i].index, static_cast<int>(i));
  EXPECT_EQ(cells[0].env, "CartPole-v0");
  EXPECT_EQ(cells[0].n, 1);
  EXPECT_EQ(cells[0].method, "tril");
  EXPECT_EQ(cells[0].seed, 3u);
  EXPECT_EQ(cells[1].seed, 4u);  // seed varies fastest
  EXPECT_EQ(cells[2].method, "bc");
  EXPECT_EQ(cells[6].n, 10);
  EXPECT_EQ(cells[12].env, "Acrobot-v1");
  EXPECT_EQ(cells[23].relative_dir(), fs::path("Acrobot-v1/10/tril+dsfn/seed-4"));

  const IrlConfig irl = cell_irl_config(c, cells[5]);  // CartPole, 1, tril+dsfn, seed 4
  EXPECT_EQ(irl.method, "tril+dsfn");
  EXPECT_EQ(irl.seed, 4u);
  EXPECT_EQ(irl.tril.max_iterations, 123);
  EXPECT_EQ(irl.al.max_iterations, 2);
  EXPECT_TRUE(irl.quiet);
  EXPECT_EQ(c.expert_path("Acrobot-v1"), "models/experts/Acrobot-v1/model.h5");
}

// A variant with its own `methods` applies to those only; a method no variant applies to runs
// once, without a variant, and `methods` is not part of the [irl] override.
TEST(ExperimentGrid, VariantsApplyToTheirMethods) {
  json j = base_grid();
  j["sizes"] = {1};
  j["seeds"] = {0};
  j["variants"] = {{"fixed", {{"methods", {"bc", "tril"}}, {"tril", {{"stopping", "fixed"}}}}},
                   {"plain", json::object()}};
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  std::vector<std::string> leaves;
  for (const Cell& cell : expand_grid(c)) {
    if (cell.env == "CartPole-v0") leaves.push_back(cell.relative_dir().parent_path().filename());
  }
  EXPECT_EQ(leaves, (std::vector<std::string>{"tril@fixed", "tril@plain", "bc@fixed", "bc@plain",
                                              "tril+dsfn@plain"}));
  EXPECT_EQ(c.variants.at("fixed"), (json{{"tril", {{"stopping", "fixed"}}}}));
  EXPECT_EQ(cell_irl_config(c, expand_grid(c)[0]).tril.stopping, il::TrilStopping::kFixed);

  j["variants"].erase("plain");
  const ExperimentConfig only = experiment_from_json(j, "grid.toml");
  leaves.clear();
  for (const Cell& cell : expand_grid(only)) {
    if (cell.env == "CartPole-v0") leaves.push_back(cell.relative_dir().parent_path().filename());
  }
  EXPECT_EQ(leaves, (std::vector<std::string>{"tril@fixed", "bc@fixed", "tril+dsfn"}));
  EXPECT_EQ(cell_irl_config(only, expand_grid(only)[2]).tril.stopping,
            il::TrilStopping::kValidation);
}

TEST(ExperimentGrid, CommittedGridsParse) {
  const ExperimentConfig smoke = load_experiment(kRepo / "experiments/smoke.toml");
  EXPECT_EQ(expand_grid(smoke).size(), 12u);
  EXPECT_EQ(smoke.eval.episodes, 5);
  EXPECT_TRUE(smoke.transfer.rewards.empty());
  EXPECT_FALSE(smoke.shared_settings().contains("transfer"));  // old output dirs stay reusable

  // The strict-batch grids: BC and TRIL × 9 (8 ways to stop: 4, then 3 of them never keeping the
  // untrained network, and 200 fixed steps; and fixed steps with online selection), IQ-Learn χ² × 2
  // inputs and W1, RCAL × 2 λ, AVRIL, ValueDICE, EDM × 2 inputs and without its occupancy term, and
  // the online-selection pair (not batch): IQ-Learn raw and the classifier, each with it.
  for (const char* env : {"cartpole", "acrobot"}) {
    const ExperimentConfig sb =
        load_experiment(kRepo / fmt::format("experiments/strict-batch-{}-v1.toml", env));
    const std::vector<Cell> sb_cells = expand_grid(sb);
    EXPECT_EQ(sb_cells.size(), 5u * (2 * 9 + 3 + 2 + 1 + 1 + 3 + 2) * 10u) << env;
    EXPECT_EQ(
        sb.variants_of("bc"),
        (std::vector<std::string>{"fixed-10000", "fixed-10000-online", "fixed-200", "kfold-10000",
                                  "kfold-10000-trained", "kfold-top1-10000",
                                  "kfold-top1-10000-trained", "validation", "validation-trained"}))
        << env;
    EXPECT_EQ(
        sb.variants_of("edm"),
        (std::vector<std::string>{"classifier-only", "classifier-only-online", "ebm", "ebm-raw"}))
        << env;
    EXPECT_EQ(sb.variants_of("avril"), std::vector<std::string>{""}) << env;
    EXPECT_EQ(sb.variants_of("iq-learn"),
              (std::vector<std::string>{"raw", "raw-online", "w1", "zscore"}))
        << env;
    // Online selection in the online variants only, at the reference's interval.
    for (const Cell& cell : sb_cells)
      EXPECT_EQ(cell_irl_config(sb, cell).online_selection.every,
                cell.variant.ends_with("-online") ? 1000 : 0)
          << cell.relative_dir();
    // ... and each trial selects on start states of its own seed block.
    for (const Cell& cell : sb_cells) {
      if (!cell.variant.ends_with("-online")) continue;
      const OnlineSelectionSettings o = cell_irl_config(sb, cell).online_selection;
      EXPECT_EQ(o.start_seed, cell.seed * kTrialSeedStride + 800'000) << cell.relative_dir();
      EXPECT_EQ(o.end_seed, cell.seed * kTrialSeedStride + 900'000) << cell.relative_dir();
    }
    // The untrained network is refused exactly in the "-trained" variants.
    for (const Cell& cell : sb_cells)
      EXPECT_EQ(cell_irl_config(sb, cell).tril.allow_untrained, !cell.variant.ends_with("-trained"))
          << cell.relative_dir();
    // TRIL+DSFN on the 10 trials, into the same directory: the same shared settings.
    const ExperimentConfig td =
        load_experiment(kRepo / fmt::format("experiments/strict-batch-{}-v1-tril-dsfn.toml", env));
    EXPECT_EQ(expand_grid(td).size(), 5u * 10u) << env;
    EXPECT_EQ(td.shared_settings(), sb.shared_settings()) << env;
    EXPECT_EQ(td.out, sb.out) << env;
  }
  // TRIL+DSFN with its π0 trained by k-fold stopping (CartPole), into the same directory: its π0 is
  // the tril@kfold-10000 cell's network.
  const ExperimentConfig cp = load_experiment(kRepo / "experiments/strict-batch-cartpole-v1.toml");
  const ExperimentConfig kf =
      load_experiment(kRepo / "experiments/strict-batch-cartpole-v1-tril-dsfn-kfold.toml");
  const std::vector<Cell> kf_cells = expand_grid(kf);
  ASSERT_EQ(kf_cells.size(), 5u * 10u);
  EXPECT_EQ(kf.shared_settings(), cp.shared_settings());
  EXPECT_EQ(kf.out, cp.out);
  Cell tril_kfold = kf_cells[0];
  tril_kfold.method = "tril";
  EXPECT_EQ(to_json_value(cell_irl_config(kf, kf_cells[0])).at("tril"),
            to_json_value(cell_irl_config(cp, tril_kfold)).at("tril"));
  EXPECT_EQ(cell_irl_config(kf, kf_cells[0]).tril.stopping, il::TrilStopping::kKFold);
  // LunarLander-v3's: fewer variants (BC and TRIL × 9; EDM raw, z-scored and its ablation; IQ-Learn
  // z-scored, raw, raw at the reference's 10⁶ steps and W1; RCAL × 2 λ; one each of the rest; the
  // online-selection pair), and its TRIL+DSFN grid into the same directory.
  const ExperimentConfig ll =
      load_experiment(kRepo / "experiments/strict-batch-lunarlander-v3.toml");
  EXPECT_EQ(expand_grid(ll).size(), 5u * (2 * 9 + 4 + 5 + 2 + 1 + 1) * 10u);
  for (const Cell& cell : expand_grid(ll)) {  // selection in the online variants only
    const IrlConfig c = cell_irl_config(ll, cell);
    EXPECT_EQ(c.online_selection.every, cell.variant.ends_with("-online") ? 1000 : 0);
    if (cell.variant == "fixed-10000-online") {
      EXPECT_EQ(c.tril.stopping, il::TrilStopping::kFixed);
      EXPECT_EQ(c.tril.max_iterations, 10000);
    }
  }
  EXPECT_EQ(ll.variants_of("edm"),
            (std::vector<std::string>{"classifier-only-raw", "classifier-only-raw-online", "ebm",
                                      "ebm-raw"}));
  EXPECT_EQ(ll.variants_of("iq-learn"),
            (std::vector<std::string>{"raw", "raw-1m", "w1", "zscore", "zscore-online"}));
  for (const Cell& cell : expand_grid(ll)) {
    if (cell.method != "iq-learn") continue;
    EXPECT_EQ(cell_irl_config(ll, cell).method_tables.at("iq_learn").at("steps").get<int64_t>(),
              cell.variant == "raw-1m" ? 1000000 : 200000);
  }
  EXPECT_EQ(ll.demos.min_return, 200.0);
  const ExperimentConfig ll_td =
      load_experiment(kRepo / "experiments/strict-batch-lunarlander-v3-tril-dsfn.toml");
  EXPECT_EQ(expand_grid(ll_td).size(), 5u * 10u);
  EXPECT_EQ(ll_td.shared_settings(), ll.shared_settings());
  EXPECT_EQ(ll_td.out, ll.out);
  // The iteration-caps ablation: the TRIL+DSFN cells of each env again, into the same directory,
  // with only DSFN's and the offline DQN's caps at a quarter of the thesis's, and with them both
  // target networks 4x faster (τ·iterations as the thesis's).
  const IrlConfig thesis;
  for (const char* env : {"cartpole-v1", "acrobot-v1", "lunarlander-v3"}) {
    const ExperimentConfig td =
        load_experiment(kRepo / fmt::format("experiments/strict-batch-{}-tril-dsfn.toml", env));
    const ExperimentConfig caps = load_experiment(
        kRepo / fmt::format("experiments/strict-batch-{}-tril-dsfn-caps.toml", env));
    EXPECT_EQ(caps.shared_settings(), td.shared_settings()) << env;
    EXPECT_EQ(caps.out, td.out) << env;
    EXPECT_EQ(caps.variants_of("tril+dsfn"),
              (std::vector<std::string>{"caps-quarter", "caps-quarter-tau"}));
    const std::vector<Cell> td_cells = expand_grid(td), caps_cells = expand_grid(caps);
    ASSERT_EQ(caps_cells.size(), 2 * td_cells.size()) << env;
    for (const Cell& cell : caps_cells) {
      const auto same = std::find_if(td_cells.begin(), td_cells.end(), [&](const Cell& c) {
        return c.n == cell.n && c.seed == cell.seed && c.method == cell.method;
      });
      ASSERT_NE(same, td_cells.end()) << cell.relative_dir();
      json got = to_json_value(cell_irl_config(caps, cell));
      const json want = to_json_value(cell_irl_config(td, *same));
      const double k = cell.variant == "caps-quarter-tau" ? 4.0 : 1.0;  // τ's factor
      EXPECT_EQ(got["dsfn"]["max_iterations"], thesis.dsfn.max_iterations / 4) << env;
      EXPECT_EQ(got["dqn"]["max_iterations"], thesis.dqn.max_iterations / 4) << env;
      EXPECT_DOUBLE_EQ(got["dsfn"]["tau"].get<double>(), k * thesis.dsfn.tau) << env;
      EXPECT_DOUBLE_EQ(got["dqn"]["tau"].get<double>(), k * thesis.dqn.tau) << env;
      for (const char* stage : {"dsfn", "dqn"}) {
        got[stage]["max_iterations"] = want[stage]["max_iterations"];
        got[stage]["tau"] = want[stage]["tau"];
      }
      EXPECT_EQ(got, want) << cell.relative_dir();
    }
  }
  // Session 20's files beside each main grid. The expert's temperature: each greedy-expert grid is
  // its main grid's protocol with the expert acting greedily, on N = 1 and 3, and its variants are
  // the main grid's, setting for setting, in a directory of its own.
  for (const char* env : {"cartpole-v1", "acrobot-v1", "lunarlander-v3"}) {
    const ExperimentConfig sb =
        load_experiment(kRepo / fmt::format("experiments/strict-batch-{}.toml", env));
    const ExperimentConfig gr =
        load_experiment(kRepo / fmt::format("experiments/strict-batch-{}-greedy-expert.toml", env));
    EXPECT_EQ(gr.demos.policy, "greedy") << env;
    EXPECT_NE(gr.out, sb.out) << env;
    ExperimentConfig as_softmax = gr;
    as_softmax.demos.policy = sb.demos.policy;
    as_softmax.demos.tau = sb.demos.tau;
    EXPECT_EQ(as_softmax.shared_settings(), sb.shared_settings()) << env;
    EXPECT_EQ(gr.sizes, (std::vector<int>{1, 3})) << env;
    const std::vector<Cell> greedy_cells = expand_grid(gr);
    EXPECT_EQ(greedy_cells.size(), 2u * (2 * 4 + 1) * 10u) << env;
    for (const Cell& cell : greedy_cells)
      EXPECT_EQ(to_json_value(cell_irl_config(gr, cell)), to_json_value(cell_irl_config(sb, cell)))
          << env << " " << cell.relative_dir();
    // The eight methods at their defaults (session 20): each cell is the main grid's or the
    // TRIL+DSFN grid's cell of the same method and variant, in the same directory.
    const ExperimentConfig td =
        load_experiment(kRepo / fmt::format("experiments/strict-batch-{}-tril-dsfn.toml", env));
    const ExperimentConfig eight =
        load_experiment(kRepo / fmt::format("experiments/strict-batch-{}-eight-methods.toml", env));
    EXPECT_EQ(eight.shared_settings(), sb.shared_settings()) << env;
    EXPECT_EQ(eight.out, sb.out) << env;
    const std::vector<Cell> cells = expand_grid(eight);
    EXPECT_EQ(cells.size(), 5u * 8u * 10u) << env;
    const std::vector<Cell> sb_cells = expand_grid(sb), td_cells = expand_grid(td);
    // Each cell of `file` is a cell of the main grid, or for TRIL+DSFN of `dsfn` (whose cells are
    // dsfn_cells), with the same configuration.
    auto expect_cells_of_the_main_grids = [&](const ExperimentConfig& file,
                                              const ExperimentConfig& dsfn,
                                              const std::vector<Cell>& dsfn_cells) {
      for (const Cell& cell : expand_grid(file)) {
        const bool is_dsfn = cell.method == "tril+dsfn";
        const std::vector<Cell>& from = is_dsfn ? dsfn_cells : sb_cells;
        const bool listed = std::any_of(from.begin(), from.end(), [&](const Cell& c) {
          return c.relative_dir() == cell.relative_dir();
        });
        ASSERT_TRUE(listed) << env << " " << cell.relative_dir();
        EXPECT_EQ(to_json_value(cell_irl_config(file, cell)),
                  to_json_value(cell_irl_config(is_dsfn ? dsfn : sb, cell)))
            << env << " " << cell.relative_dir();
      }
    };
    expect_cells_of_the_main_grids(eight, td, td_cells);
    std::set<std::string> methods;
    for (const Cell& cell : cells) methods.insert(cell.method);
    EXPECT_EQ(methods.size(), 8u) << env;
    // Which steps are kept (session 21): the same protocol and cells at N = 1 and 3 with the
    // kept steps' phase moved to t = K/2, K + K/2, ...; each cell is the main grid's (or, for
    // TRIL+DSFN, the caps grid's) cell of the same method and variant, setting for setting.
    const ExperimentConfig off =
        load_experiment(kRepo / fmt::format("experiments/strict-batch-{}-offset.toml", env));
    EXPECT_EQ(off.demos.subsample_offset, sb.demos.subsample / 2) << env;
    EXPECT_EQ(sb.demos.subsample_offset, 0) << env;
    EXPECT_NE(off.out, sb.out) << env;
    ExperimentConfig at_zero = off;
    at_zero.demos.subsample_offset = 0;
    EXPECT_EQ(at_zero.shared_settings(), sb.shared_settings()) << env;
    EXPECT_EQ(off.sizes, (std::vector<int>{1, 3})) << env;
    const ExperimentConfig caps = load_experiment(
        kRepo / fmt::format("experiments/strict-batch-{}-tril-dsfn-caps.toml", env));
    EXPECT_EQ(expand_grid(off).size(), 2u * 10u * 10u) << env;
    expect_cells_of_the_main_grids(off, caps, expand_grid(caps));
    // One setting each, the method's defaults: each variant overrides nothing away from them (EDM's
    // ebm-raw names its default input), so the cell's configuration is the variant-free one.
    for (const Cell& cell : cells) {
      Cell defaults = cell;
      defaults.variant.clear();
      EXPECT_EQ(to_json_value(cell_irl_config(eight, cell)),
                to_json_value(cell_irl_config(eight, defaults)))
          << env << " " << cell.relative_dir();
    }
  }
  const ExperimentConfig rt = load_experiment(kRepo / "experiments/reward-transfer.toml");
  EXPECT_EQ(expand_grid(rt).size(), 3u * 3u * 3u * 3u);
  EXPECT_EQ(rt.transfer.rewards, (std::vector<std::string>{"learned", "random", "zero"}));
  EXPECT_EQ(rt.transfer.steps, 0);
  EXPECT_EQ(rt.transfer.episodes, 100);

  // Variants expand in name order, 5 seeds inside: all-iterations, no-constraint, noise, pi0-bc,
  // pi0-uniform, thesis, uniform-model, uniform-off-policy.
  const ExperimentConfig ab = load_experiment(kRepo / "experiments/loop-ablation.toml");
  const std::vector<Cell> ab_cells = expand_grid(ab);
  EXPECT_EQ(ab_cells.size(), 3u * 2u * 5u * 8u);
  EXPECT_EQ(ab_cells[0].relative_dir(), fs::path("CartPole-v0/1/tril+dsfn@all-iterations/seed-0"));
  auto variant = [&](int k) { return cell_irl_config(ab, ab_cells[static_cast<std::size_t>(k)]); };
  const IrlConfig defaults;
  EXPECT_EQ(variant(0).al.stop_rule, StopRule::kNone);
  EXPECT_EQ(variant(0).al.max_iterations, 5);
  ASSERT_EQ(ab_cells[5].variant, "no-constraint");
  EXPECT_DOUBLE_EQ(variant(5).dqn.bcq_threshold, 0.0);
  ASSERT_EQ(ab_cells[10].variant, "noise");
  EXPECT_EQ(variant(10).al.stop_rule, defaults.al.stop_rule);
  EXPECT_EQ(variant(10).al.contrast, Contrast::kAuto);
  EXPECT_DOUBLE_EQ(variant(10).dqn.bcq_threshold, defaults.dqn.bcq_threshold);
  EXPECT_EQ(variant(15).pi0, "bc");
  EXPECT_EQ(variant(20).pi0, "uniform");
  ASSERT_EQ(ab_cells[25].variant, "thesis");
  EXPECT_EQ(variant(25).al.stop_rule, StopRule::kThesis);
  EXPECT_EQ(variant(25).al.contrast, Contrast::kNone);
  ASSERT_EQ(ab_cells[30].variant, "uniform-model");
  EXPECT_EQ(variant(30).al.contrast, Contrast::kUniformModel);
  ASSERT_EQ(ab_cells[35].variant, "uniform-off-policy");
  EXPECT_EQ(variant(35).al.contrast, Contrast::kUniform);
  EXPECT_EQ(ab.transfer.rewards, (std::vector<std::string>{"learned"}));
  // The fresh trial of the two contrasts runs into the ablation's directory: same shared settings.
  const ExperimentConfig cc = load_experiment(kRepo / "experiments/contrast-check.toml");
  EXPECT_EQ(expand_grid(cc).size(), 3u * 2u * 1u * 2u);
  EXPECT_EQ(cc.shared_settings(), ab.shared_settings());
  EXPECT_EQ(cc.variants.at("uniform-model"), ab.variants.at("uniform-model"));
  // The Figure 4.5.1 grid names the baselines; it parses once the pipeline knows every method.
  const json fig = load_toml_as_json(kRepo / "experiments/figure-4-5-1.toml");
  EXPECT_EQ(fig["envs"].size() * fig["sizes"].size() * fig["methods"].size() * fig["seeds"].size(),
            3u * 4u * 6u * 5u);
  bool all_known = true;
  for (const auto& m : fig["methods"]) {
    try {
      find_method(m.get<std::string>());
    } catch (const Error&) {
      all_known = false;
    }
  }
  if (all_known) {
    EXPECT_EQ(expand_grid(load_experiment(kRepo / "experiments/figure-4-5-1.toml")).size(), 360u);
  } else {
    EXPECT_NE(parse_error(fig).find("methods["), std::string::npos);
  }
}

TEST(ExperimentGrid, BadConfigsNameTheField) {
  auto with = [](const char* key, json value) {
    json j = base_grid();
    j[key] = std::move(value);
    return parse_error(j);
  };
  auto contains = [](const std::string& msg, const std::string& part) {
    return msg.find(part) != std::string::npos;
  };
  EXPECT_TRUE(contains(with("envs", {"CartPole-v0", "Pong-v5"}),
                       "grid.toml: envs[1]: unknown "
                       "environment 'Pong-v5'"));
  EXPECT_TRUE(contains(with("methods", {"tril", "magic"}), "grid.toml: methods[1]:"));
  EXPECT_TRUE(contains(with("methods", {"tril", "magic"}), "magic"));
  EXPECT_TRUE(contains(with("envs", json::array()), "envs: must not be empty"));
  EXPECT_TRUE(contains(with("methods", json::array()), "methods: must not be empty"));
  EXPECT_TRUE(contains(with("seeds", json::array()), "seeds: must not be empty"));
  EXPECT_TRUE(contains(with("sizes", json::array()), "sizes: must not be empty"));
  EXPECT_TRUE(contains(with("sizes", {1, 0}), "sizes[1]: must be in [1,"));
  EXPECT_TRUE(contains(with("sizes", {-3}), "sizes[0]: must be in [1,"));
  EXPECT_TRUE(contains(with("sizes", {1.5}), "sizes[0]: must be an integer"));
  EXPECT_TRUE(contains(with("sizes", {"10"}), "sizes[0]: must be an integer"));
  EXPECT_TRUE(contains(with("sizes", {10, 10}), "sizes[1]: 10 is repeated"));
  EXPECT_TRUE(contains(with("sizes", 10), "sizes: must be a list"));
  EXPECT_TRUE(contains(with("seeds", {-1}), "seeds[0]: must be in [0,"));
  EXPECT_TRUE(contains(with("colour", "red"), "unknown key 'colour'"));
  EXPECT_TRUE(contains(with("eval", {{"episodes", 0}}), "grid.toml: eval.episodes: must be in"));
  EXPECT_TRUE(contains(with("eval", {{"rounds", 3}}), "eval: unknown key 'rounds'"));
  EXPECT_TRUE(contains(with("demos", {{"heldout_seed", 5}}), "start seeds overlap"));
  EXPECT_TRUE(contains(with("sizes", {600000}), "must be in [1, 500000]"));
  EXPECT_TRUE(contains(with("irl", {{"tril", {{"lambada", 1}}}}), "irl.tril"));
  EXPECT_TRUE(contains(with("irl", {{"method", "bc"}}), "irl.method: set per cell"));
  EXPECT_TRUE(contains(with("experts", {{"MountainCar-v0", "x.h5"}}), "not one of envs"));
  // [transfer]
  EXPECT_TRUE(contains(with("transfer", {{"rewards", {"learned", "true"}}}),
                       "grid.toml: transfer.rewards[1]: unknown 'true' (expected learned, random "
                       "or zero)"));
  EXPECT_TRUE(contains(with("transfer", {{"rewards", {"zero", "zero"}}}),
                       "transfer.rewards[1]: 'zero' is repeated"));
  EXPECT_TRUE(contains(with("transfer", {{"steps", -1}}), "transfer.steps: must be >= 0"));
  EXPECT_TRUE(contains(with("transfer", {{"episodes", 0}}), "transfer.episodes: must be in"));
  EXPECT_TRUE(contains(with("transfer", {{"rounds", 1}}), "transfer: unknown key 'rounds'"));
  EXPECT_TRUE(contains(with("transfer", {{"rewards", {"learned"}}, {"seed", 500'050}}),
                       "start seeds overlap"));
  // Not overlapping when nothing transfers: the unused offset is not checked.
  EXPECT_EQ(with("transfer", {{"seed", 500'050}}), "");
  // [variants.<name>]
  EXPECT_TRUE(contains(with("variants", {{"a b", json::object()}}),
                       "grid.toml: variants: 'a b' is not a variant name"));
  EXPECT_TRUE(contains(with("variants", {{"1st", json::object()}}), "'1st' is not a variant name"));
  EXPECT_TRUE(contains(with("variants", json::object()), "variants: must be a table of"));
  EXPECT_TRUE(contains(with("variants", {{"v", 3}}), "variants.v: must be a table"));
  EXPECT_TRUE(contains(with("variants", {{"v", {{"dqn", {{"bcq_treshold", 0}}}}}}),
                       "grid.toml: variants.v.dqn: unknown key 'bcq_treshold'"));
  EXPECT_TRUE(contains(with("variants", {{"v", {{"seed", 3}}}}), "variants.v.seed: set per cell"));
  EXPECT_TRUE(
      contains(with("variants", {{"v", {{"methods", {"bc", "lstd-mu"}}}}}),
               "grid.toml: variants.v.methods: 'lstd-mu' is not one of the grid's methods"));
  EXPECT_TRUE(
      contains(with("variants", {{"v", {{"methods", "bc"}}}}), "variants.v: methods: must be"));
  EXPECT_TRUE(contains(with("variants", {{"v", {{"train_fraction", 2}}}}),
                       "grid.toml: variants.v.train_fraction: must be in (0, 1)"));
  // [demos] policy / tau / subsample
  EXPECT_TRUE(contains(with("demos", {{"min_return", "high"}}), "demos.min_return: wrong type"));
  EXPECT_TRUE(contains(with("demos", {{"min_return", 1.0}, {"seed", 499'990}}),
                       "start seeds overlap"));  // 20 attempts per episode reach eval.seed
  EXPECT_TRUE(
      contains(with("demos", {{"policy", "boltzmann"}}),
               "grid.toml: demos.policy: unknown 'boltzmann' (expected greedy or softmax)"));
  EXPECT_TRUE(
      contains(with("demos", {{"policy", "softmax"}}), "demos.tau: must be finite and > 0"));
  EXPECT_TRUE(contains(with("demos", {{"tau", 0.5}}), "demos.tau: is the temperature of"));
  EXPECT_TRUE(contains(with("demos", {{"subsample", 0}}), "demos.subsample: must be >= 1"));
  EXPECT_TRUE(contains(with("demos", {{"subsample", 4}, {"subsample_offset", 4}}),
                       "demos.subsample_offset: must be in [0, subsample = 4), got 4"));
  EXPECT_TRUE(contains(with("demos", {{"subsample_offset", 1}}),
                       "demos.subsample_offset: must be in [0, subsample = 1), got 1"));
  json nav = base_grid();
  nav["envs"] = {"HypercubeNav-d5-v0"};
  nav["demos"] = {{"policy", "softmax"}, {"tau", 1.0}};
  EXPECT_TRUE(contains(parse_error(nav), "samples a Q-network expert; HypercubeNav-d5-v0's expert"))
      << parse_error(nav);
  json missing = base_grid();
  missing.erase("seeds");
  EXPECT_TRUE(contains(parse_error(missing), "seeds: missing"));
}

// Variants: one more axis between method and seed; each cell's IRL settings are [irl] merged with
// its variant (deeply: a variant's al.max_iterations keeps [irl]'s al.margin_tolerance).
TEST(ExperimentGrid, VariantsExpandAndMerge) {
  json j = base_grid();
  j["methods"] = {"tril", "tril+dsfn"};
  j["irl"] = {{"al", {{"max_iterations", 2}, {"margin_tolerance", 0.5}}}};
  j["variants"] = {{"short", {{"al", {{"max_iterations", 1}}}}}, {"base", json::object()}};
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  const std::vector<Cell> cells = expand_grid(c);
  ASSERT_EQ(cells.size(), 2u * 2u * 2u * 2u * 2u);
  EXPECT_EQ(cells[0].variant, "base");  // by name
  EXPECT_EQ(cells[1].variant, "base");  // seed fastest
  EXPECT_EQ(cells[2].variant, "short");
  EXPECT_EQ(cells[4].method, "tril+dsfn");
  EXPECT_EQ(cells[2].relative_dir(), fs::path("CartPole-v0/1/tril@short/seed-3"));
  const IrlConfig base = cell_irl_config(c, cells[0]), shorter = cell_irl_config(c, cells[2]);
  EXPECT_EQ(base.al.max_iterations, 2);
  EXPECT_EQ(shorter.al.max_iterations, 1);
  EXPECT_DOUBLE_EQ(shorter.al.margin_tolerance, 0.5);
  EXPECT_EQ(shorter.seed, 3u);
  // Variants are an axis, not a shared setting; experiment.json records them.
  EXPECT_FALSE(c.shared_settings().contains("variants"));
  EXPECT_EQ(c.to_json()["variants"]["short"], j["variants"]["short"]);
}

// A grid over some of a directory's envs may run into it (to redo one env's cells): the record
// keeps the union of envs and experts. Another expert for a recorded env, or other shared
// settings, is refused with the file named, and the record is left as it was.
TEST(ExperimentGrid, RecordAcceptsFewerEnvsButKeepsEachEnvsExpert) {
  const fs::path out = fresh_dir("record");
  record_experiment(experiment_from_json(base_grid(), "full.toml"), out);
  json fewer = base_grid();
  fewer["envs"] = {"Acrobot-v1"};
  fewer["methods"] = {"tril+dsfn"};
  record_experiment(experiment_from_json(fewer, "fewer.toml"), out);
  const json record = json::parse(read_text_file(out / "experiment.json"));
  EXPECT_EQ(record["envs"], json({"CartPole-v0", "Acrobot-v1"}));
  EXPECT_EQ(record["shared"]["experts"].size(), 2u);
  EXPECT_EQ(record["shared"]["experts"]["CartPole-v0"], "models/experts/CartPole-v0/model.h5");

  const auto error = [&](const json& j) -> std::string {
    try {
      record_experiment(experiment_from_json(j, "other.toml"), out);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  json other_expert = fewer;
  other_expert["experts"] = {{"Acrobot-v1", "elsewhere/model.h5"}};
  const std::string e1 = error(other_expert);
  EXPECT_NE(e1.find("experiment.json: Acrobot-v1's demonstrations were recorded from expert"),
            std::string::npos)
      << e1;
  EXPECT_NE(e1.find("elsewhere/model.h5"), std::string::npos) << e1;
  json other_eval = fewer;
  other_eval["eval"] = {{"episodes", 7}};
  EXPECT_NE(error(other_eval).find("other shared settings"), std::string::npos);
  EXPECT_EQ(json::parse(read_text_file(out / "experiment.json")), record);
  fs::remove_all(out);
}

// A directory recorded before [demos] had policy / tau / subsample / subsample_offset still takes
// its grid: the record is compared as bound, with defaults filled.
TEST(ExperimentGrid, RecordFromBeforeNewDemosKeysStillMatches) {
  const fs::path out = fresh_dir("record_old_demos");
  const ExperimentConfig c = experiment_from_json(base_grid(), "grid.toml");
  record_experiment(c, out);
  json old = json::parse(read_text_file(out / "experiment.json"));
  for (const char* key : {"policy", "tau", "subsample", "subsample_offset"})
    old["shared"]["demos"].erase(key);
  write_text_atomically(out / "experiment.json", old.dump());
  EXPECT_NO_THROW(record_experiment(c, out));
  json softmax = base_grid();
  softmax["demos"] = {{"policy", "softmax"}, {"tau", 1.0}};
  try {
    record_experiment(experiment_from_json(softmax, "softmax.toml"), out);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("other shared settings"), std::string::npos) << e.what();
  }
  fs::remove_all(out);
}

// A one-cell grid on CartPole-v0 (BC, N = 2, trial 0, 2 evaluation episodes, 200 steps) with the
// committed expert and the given [demos] table.
json cartpole_bc_grid(json demos) {
  json j = base_grid();
  j["envs"] = {"CartPole-v0"};
  j["sizes"] = {2};
  j["methods"] = {"bc"};
  j["seeds"] = {0};
  j["demos"] = std::move(demos);
  j["eval"] = {{"episodes", 2}};
  j["irl"] = {{"tril", {{"max_iterations", 200}}}};
  j["experts"] = {{"CartPole-v0", (kRepo / "models/experts/CartPole-v0/model.h5").string()}};
  return j;
}

// [demos] policy = "softmax", subsample = K: the strict-batch protocol's stochastic expert and
// every K-th step, recorded and cut by the grid itself.
TEST(ExperimentGrid, SoftmaxDemosAndSubsampledCells) {
  const fs::path out = fresh_dir("softmax_demos");
  json j = cartpole_bc_grid(
      {{"policy", "softmax"}, {"tau", 0.1}, {"subsample", 4}, {"heldout_episodes", 2}});
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  record_experiment(c, out);
  prepare_demos(c, out, "CartPole-v0", 0);
  const Dataset demos = load_dataset(demos_path(out, "CartPole-v0", 0));
  // Softmax: the recorded actions are not all the greedy expert's.
  const auto greedy = load_policy_file(c.expert_path("CartPole-v0"));
  EXPECT_LT(top1_accuracy(*greedy, demos), 0.99) << top1_accuracy(*greedy, demos);
  EXPECT_GT(top1_accuracy(*greedy, demos), 0.6) << top1_accuracy(*greedy, demos);
  // The same rule records the same episodes again (the action draws are seeded).
  fs::remove_all(out / "demos");
  prepare_demos(c, out, "CartPole-v0", 0);
  const Dataset again = load_dataset(demos_path(out, "CartPole-v0", 0));
  EXPECT_EQ(again.actions, demos.actions);
  // The cell trains on every 4th step of its 2 whole episodes.
  const json e = run_cell(c, out, expand_grid(c)[0]);
  const Dataset cut = subsample_episodes(demos.first_n_episodes(2), 4);
  EXPECT_EQ(e.at("demo_transitions").get<int64_t>(), cut.num_transitions());
  EXPECT_LT(cut.num_transitions(), demos.first_n_episodes(2).num_transitions() / 3);
  fs::remove_all(out);
}

// [demos] subsample_offset: the cells keep t = o, o + K, ... of the same recorded episodes.
TEST(ExperimentGrid, SubsampleOffsetCellsKeepTheOtherPhase) {
  const fs::path out = fresh_dir("subsample_offset");
  json j = cartpole_bc_grid({{"subsample", 7}, {"subsample_offset", 6}, {"heldout_episodes", 2}});
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  EXPECT_EQ(c.demos.subsample_offset, 6);
  record_experiment(c, out);
  prepare_demos(c, out, "CartPole-v0", 0);
  const Dataset whole = load_dataset(demos_path(out, "CartPole-v0", 0)).first_n_episodes(2);
  const json e = run_cell(c, out, expand_grid(c)[0]);
  // The greedy CartPole-v0 expert's episodes last 200 steps: t = 6, 13, ..., 195 keeps 28 of
  // each, t = 0, 7, ..., 196 would keep 29.
  EXPECT_EQ(e.at("demo_transitions").get<int64_t>(),
            subsample_episodes(whole, 7, 6).num_transitions());
  EXPECT_EQ(e.at("demo_transitions").get<int64_t>(), 56);
  EXPECT_EQ(subsample_episodes(whole, 7).num_transitions(), 58);
  fs::remove_all(out);
}

// A recording's cache is reused as it is when the rule matches: prepared again, the demonstrations
// file is not rewritten. (Its rule has no "files"; reading that key for the prepared-files message
// was undefined behaviour, which mostly threw and so re-recorded, and sometimes crashed.)
TEST(ExperimentGrid, RecordedDemosAreReusedNotRecordedAgain) {
  const fs::path out = fresh_dir("demos_reused");
  json j = cartpole_bc_grid({{"heldout_episodes", 2}});
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  record_experiment(c, out);
  prepare_demos(c, out, "CartPole-v0", 0);
  // A stand-in with other episodes: a reused cache keeps it, a new recording would replace it.
  auto sim = make_env("CartPole-v0");
  RolloutSettings rs;
  rs.episodes = 3;  // 600 steps, where the cache holds 2 episodes of 200
  rs.seed = 5;
  const Dataset stand_in =
      collect_episodes(*sim, *load_policy_file(c.expert_path("CartPole-v0")), rs);
  save_dataset(demos_path(out, "CartPole-v0", 0), stand_in);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NO_THROW(prepare_demos(c, out, "CartPole-v0", 0));
    testing::expect_same_dataset(load_dataset(demos_path(out, "CartPole-v0", 0)), stand_in);
  }
  // Another rule records again.
  json other = j;
  other["demos"]["seed"] = 7;
  prepare_demos(experiment_from_json(other, "other.toml"), out, "CartPole-v0", 0);
  EXPECT_NE(load_dataset(demos_path(out, "CartPole-v0", 0)).num_transitions(),
            stand_in.num_transitions());
  fs::remove_all(out);
}

// [demos] keep_next = false: the cells' data is (s, a)-only (the recording keeps its s'), and a
// grid that lists a method reading s' is refused before anything runs.
TEST(ExperimentGrid, KeepNextFalseGivesSaOnlyCells) {
  const fs::path out = fresh_dir("sa_only_cells");
  json j = base_grid();
  j["envs"] = {"CartPole-v0"};
  j["sizes"] = {2};
  j["methods"] = {"bc", "tril"};
  j["seeds"] = {0};
  j["demos"] = {{"subsample", 4}, {"heldout_episodes", 2}, {"keep_next", false}};
  j["eval"] = {{"episodes", 2}};
  j["irl"] = {{"tril", {{"max_iterations", 200}}}};
  j["experts"] = {{"CartPole-v0", (kRepo / "models/experts/CartPole-v0/model.h5").string()}};
  EXPECT_EQ(parse_error(j),
            "grid.toml: methods[1]: tril needs next observations (s'), and demos.keep_next = "
            "false gives the cells none (bc, edm and random run without)");
  j["methods"] = {"bc"};
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  record_experiment(c, out);
  prepare_demos(c, out, "CartPole-v0", 0);
  EXPECT_TRUE(load_dataset(demos_path(out, "CartPole-v0", 0)).has_next_observations());
  const Cell cell = expand_grid(c)[0];
  const json e = run_cell(c, out, cell);
  EXPECT_EQ(
      e.at("demo_transitions").get<int64_t>(),
      subsample_episodes(load_dataset(demos_path(out, "CartPole-v0", 0)).first_n_episodes(2), 4)
          .num_transitions());
  EXPECT_NE(read_text_file(out / cell.relative_dir() / "log.txt").find(", (s, a) only)"),
            std::string::npos);
  fs::remove_all(out);
}

// [demos] files: each trial's cells take the first n episodes of its own prepared file (copied
// into the grid directory with its fingerprint); a file that changes later, or does not fit the
// env, is an error naming it.
TEST(ExperimentGrid, PreparedFilesPerTrial) {
  const fs::path out = fresh_dir("prepared_files"), prep = fresh_dir("prepared_files_src");
  const auto expert = load_policy_file(kRepo / "models/experts/CartPole-v0/model.h5");
  auto record = [&](uint64_t seed, int episodes, const std::string& env) {
    auto sim = make_env(env);
    RolloutSettings rs;
    rs.episodes = episodes;
    rs.seed = seed;
    return collect_episodes(*sim, *expert, rs);
  };
  fs::create_directories(prep / "CartPole-v0");
  const Dataset trial0 = record(11, 3, "CartPole-v0"), trial1 = record(77, 3, "CartPole-v0");
  save_dataset(prep / "CartPole-v0" / "trial-0.h5", trial0);
  save_dataset(prep / "CartPole-v0" / "trial-1.h5", trial1);
  json j = base_grid();
  j["envs"] = {"CartPole-v0"};
  j["sizes"] = {2};
  j["methods"] = {"bc"};
  j["seeds"] = {0, 1};
  j["demos"] = {{"heldout_episodes", 2},
                {"subsample", 2},
                {"files", (prep / "{env}" / "trial-{seed}.h5").string()}};
  j["eval"] = {{"episodes", 2}};
  j["irl"] = {{"tril", {{"max_iterations", 200}}}};
  j["experts"] = {{"CartPole-v0", (kRepo / "models/experts/CartPole-v0/model.h5").string()}};
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  EXPECT_EQ(prepared_demos_path(c.demos, "CartPole-v0", 1), prep / "CartPole-v0" / "trial-1.h5");
  record_experiment(c, out);
  prepare_demos(c, out, "CartPole-v0", 0);
  prepare_demos(c, out, "CartPole-v0", 1);
  testing::expect_same_dataset(load_dataset(demos_path(out, "CartPole-v0", 1)), trial1);
  EXPECT_TRUE(fs::exists(heldout_path(out, "CartPole-v0", 1)));  // still the expert's
  const std::vector<Cell> cells = expand_grid(c);
  ASSERT_EQ(cells.size(), 2u);
  ASSERT_EQ(cells[1].seed, 1u);
  const json e = run_cell(c, out, cells[1]);
  EXPECT_EQ(e.at("demo_transitions").get<int64_t>(),
            subsample_episodes(trial1.first_n_episodes(2), 2).num_transitions());
  // Prepared again unchanged: reused. Changed: refused.
  EXPECT_NO_THROW(prepare_demos(c, out, "CartPole-v0", 0));
  save_dataset(prep / "CartPole-v0" / "trial-0.h5", record(12, 3, "CartPole-v0"));
  try {
    prepare_demos(c, out, "CartPole-v0", 0);
    ADD_FAILURE() << "no error";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("trial-0.h5 changed since this grid directory copied"),
              std::string::npos)
        << err.what();
  }
  // Files that do not fit: each a one-line error naming the file.
  auto prepare_error = [&](json demos, json sizes = json::array({2})) {
    json g = j;
    g["demos"] = std::move(demos);
    g["sizes"] = std::move(sizes);
    const ExperimentConfig bad = experiment_from_json(g, "grid.toml");
    const fs::path o = fresh_dir("prepared_files_bad");
    record_experiment(bad, o);
    std::string msg = "(no error)";
    try {
      prepare_demos(bad, o, "CartPole-v0", 1);
    } catch (const Error& err) {
      msg = err.what();
    }
    fs::remove_all(o);
    return msg;
  };
  EXPECT_NE(prepare_error({{"files", (prep / "none-{seed}.h5").string()}})
                .find("none-1.h5 (for CartPole-v0, trial 1) not found"),
            std::string::npos);
  Dataset acro = trial0;
  acro.env_id = "Acrobot-v1";
  save_dataset(prep / "acro.h5", acro);
  EXPECT_NE(prepare_error({{"files", (prep / "acro.h5").string()}}).find("holds Acrobot-v1"),
            std::string::npos);
  Dataset wide = trial0;
  wide.env_id.clear();
  wide.observations.conservativeResize(Eigen::NoChange, 5);
  wide.next_observations.conservativeResize(Eigen::NoChange, 5);
  wide.observations.col(4).setZero();  // conservativeResize leaves the new column unset
  wide.next_observations.col(4).setZero();
  save_dataset(prep / "wide.h5", wide);
  EXPECT_NE(prepare_error({{"files", (prep / "wide.h5").string()}}).find("has 5 observations"),
            std::string::npos);
  EXPECT_NE(prepare_error({{"files", (prep / "CartPole-v0" / "trial-{seed}.h5").string()}}, {5})
                .find("has 3 episodes; the grid's largest size needs 5"),
            std::string::npos);
  // Settings that cannot go with it: when the grid is read.
  json typo = j;
  typo["demos"] = {{"files", "p/{env}/trial-{trial}.h5"}};
  EXPECT_NE(parse_error(typo).find("only {env} and {seed} may stand in braces"), std::string::npos)
      << parse_error(typo);
  json filtered = j;
  filtered["demos"] = {{"files", "p/{env}.h5"}, {"min_return", 100.0}};
  EXPECT_NE(parse_error(filtered).find("min_return filters a recording"), std::string::npos);
  fs::remove_all(out);
  fs::remove_all(prep);
}

// [demos] min_return keeps the episodes at the expert's level: the first ones of the trial's
// sequence whose return reaches it (the unfiltered recording's, in order), and says so when too
// few do.
TEST(ExperimentGrid, MinReturnKeepsTheQualifyingEpisodesInOrder) {
  const fs::path out = fresh_dir("min_return_demos");
  json j = base_grid();
  j["envs"] = {"CartPole-v0"};
  j["sizes"] = {8};
  j["methods"] = {"bc"};
  j["seeds"] = {0};
  j["demos"] = {{"policy", "softmax"}, {"tau", 0.3}, {"heldout_episodes", 2}};
  j["experts"] = {{"CartPole-v0", (kRepo / "models/experts/CartPole-v0/model.h5").string()}};
  const ExperimentConfig all = experiment_from_json(j, "grid.toml");
  prepare_demos(all, out, "CartPole-v0", 0);
  const Dataset whole = load_dataset(demos_path(out, "CartPole-v0", 0));
  std::vector<double> returns = whole.episode_returns();
  std::vector<double> sorted = returns;
  std::sort(sorted.begin(), sorted.end());
  const double threshold = sorted[4];  // about half of the episodes reach it
  ASSERT_LT(sorted.front(), threshold) << "every episode scores the same: no filter to test";
  std::vector<int> qualifying;
  for (int e = 0; e < whole.num_episodes(); ++e)
    if (returns[static_cast<std::size_t>(e)] >= threshold) qualifying.push_back(e);
  ASSERT_GE(qualifying.size(), 3u);

  const fs::path filtered_out = fresh_dir("min_return_demos_filtered");
  j["sizes"] = {3};
  j["demos"]["min_return"] = threshold;
  const ExperimentConfig filtered = experiment_from_json(j, "grid.toml");
  prepare_demos(filtered, filtered_out, "CartPole-v0", 0);
  const Dataset kept = load_dataset(demos_path(filtered_out, "CartPole-v0", 0));
  ASSERT_EQ(kept.num_episodes(), 3);
  for (int k = 0; k < 3; ++k) {
    const Episode a = kept.episode(k), b = whole.episode(qualifying[static_cast<std::size_t>(k)]);
    EXPECT_EQ(a.actions, b.actions) << "kept episode " << k;
    EXPECT_GE(kept.episode_returns()[static_cast<std::size_t>(k)], threshold);
  }
  const json meta = json::parse(read_text_file(filtered_out / "demos/CartPole-v0/seed-0.json"));
  EXPECT_EQ(meta["rule"]["min_return"], threshold);
  EXPECT_EQ(meta["attempts"], qualifying[2] + 1);  // episodes run until the third qualified

  j["demos"]["min_return"] = 1e9;
  const fs::path none_out = fresh_dir("min_return_none");
  try {
    prepare_demos(experiment_from_json(j, "grid.toml"), none_out, "CartPole-v0", 0);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("grid.toml: demos.min_return 1000000000: only 0 of 60 "
                                         "CartPole-v0 episodes"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(out);
  fs::remove_all(filtered_out);
  fs::remove_all(none_out);
}

// A grid over an env the directory has not seen joins it (an ablation run one env at a time).
TEST(ExperimentGrid, RecordAcceptsAnEnvNewToTheDirectory) {
  const fs::path out = fresh_dir("record_new_env");
  json first = base_grid();
  first["envs"] = {"CartPole-v0"};
  record_experiment(experiment_from_json(first, "first.toml"), out);
  json second = base_grid();
  second["envs"] = {"Acrobot-v1"};
  EXPECT_NO_THROW(record_experiment(experiment_from_json(second, "second.toml"), out));
  const json record = json::parse(read_text_file(out / "experiment.json"));
  EXPECT_EQ(record["envs"], json({"CartPole-v0", "Acrobot-v1"}));
  EXPECT_EQ(record["shared"]["experts"]["Acrobot-v1"], "models/experts/Acrobot-v1/model.h5");
  fs::remove_all(out);
}

TEST(ExperimentGrid, MissingExpertIsAnError) {
  json j = base_grid();
  j["experts_dir"] = "/nonexistent/experts";
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  try {
    check_experts_exist(c);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/experts/CartPole-v0/model.h5"),
              std::string::npos);
  }
}

TEST(ExperimentGrid, FailedCellLeavesNoDirectory) {
  const fs::path out = fresh_dir("failed_cell");
  json j = base_grid();
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  const Cell cell = expand_grid(c)[0];
  EXPECT_THROW(run_cell(c, out, cell), Error);  // no cached demonstrations
  EXPECT_FALSE(cell_done(c, out, cell));
  const fs::path parent = (out / cell.relative_dir()).parent_path();
  if (fs::exists(parent)) {
    EXPECT_TRUE(fs::is_empty(parent));
  }
  fs::remove_all(out);
}

// A finished cell counts as done only with the settings the grid would run it with now.
TEST(ExperimentGrid, CellStatusComparesTheRecordedSettings) {
  const fs::path out = fresh_dir("cell_status");
  const ExperimentConfig c = experiment_from_json(base_grid(), "grid.toml");
  const Cell cell = expand_grid(c)[0];
  const fs::path dir = out / cell.relative_dir();
  EXPECT_EQ(cell_status(c, out, cell).state, CellState::kTodo);
  fs::create_directories(dir);
  write_text_atomically(dir / "eval.json", "{}");
  EXPECT_EQ(cell_status(c, out, cell).state, CellState::kStale);  // no config.toml
  IrlConfig as_run = irl_settings_as_run(cell_irl_config(c, cell));
  write_text_atomically(dir / "config.toml", json_to_toml(to_json_value(as_run)));
  EXPECT_EQ(cell_status(c, out, cell).state, CellState::kDone);
  EXPECT_TRUE(cell_done(c, out, cell));
  as_run.al.max_iterations = 3;
  write_text_atomically(dir / "config.toml", json_to_toml(to_json_value(as_run)));
  const CellStatus st = cell_status(c, out, cell);
  EXPECT_EQ(st.state, CellState::kStale);
  EXPECT_EQ(st.differs, "/al/max_iterations");
  write_text_atomically(dir / "config.toml", "method = [");
  EXPECT_EQ(cell_status(c, out, cell).state, CellState::kStale);
  // A cell recorded before a setting existed ([online_selection], added in session 16) is done
  // while the grid keeps the setting's default, and stale once it asks for another value.
  as_run.al.max_iterations = irl_settings_as_run(cell_irl_config(c, cell)).al.max_iterations;
  json older = to_json_value(as_run);
  older.erase("online_selection");
  write_text_atomically(dir / "config.toml", json_to_toml(older));
  EXPECT_EQ(cell_status(c, out, cell).state, CellState::kDone);
  json asks = base_grid();
  asks["methods"] = {"iq-learn", "edm"};
  const ExperimentConfig c1 = experiment_from_json(asks, "grid.toml");
  asks["irl"]["online_selection"] = {{"every", 1000}};
  const ExperimentConfig c2 = experiment_from_json(asks, "grid.toml");
  const Cell iq = expand_grid(c1)[0];
  const fs::path iq_dir = out / iq.relative_dir();
  fs::create_directories(iq_dir);
  write_text_atomically(iq_dir / "eval.json", "{}");
  write_text_atomically(iq_dir / "config.toml",
                        json_to_toml(to_json_value(irl_settings_as_run(cell_irl_config(c1, iq)))));
  EXPECT_EQ(cell_status(c1, out, iq).state, CellState::kDone);
  const CellStatus st2 = cell_status(c2, out, iq);
  EXPECT_EQ(st2.state, CellState::kStale);
  EXPECT_TRUE(st2.differs.starts_with("/online_selection/")) << st2.differs;  // every, end_seed
  fs::remove_all(out);
}

// [online_selection] is refused when the grid is read for a method that cannot select online,
// and for bc and tril without fixed steps (it replaces their early stopping).
TEST(ExperimentGrid, OnlineSelectionOnlyForMethodsThatSelectOnline) {
  json j = base_grid();
  j["irl"]["online_selection"] = {{"every", 1000}};
  j["irl"]["tril"] = {{"stopping", "fixed"}};
  EXPECT_EQ(parse_error(j),
            "grid.toml: irl.online_selection.every: method tril+dsfn does not select online "
            "(avril, bc, edm, iq-learn, rcal, tril and valuedice do; give the variant methods = "
            "[...])");
  j = base_grid();
  j["methods"] = {"bc", "iq-learn"};
  j["variants"]["online"] = {{"online_selection", {{"every", 1000}}}};
  EXPECT_EQ(parse_error(j),
            "grid.toml: variants.online: method bc: online_selection.every: bc chooses "
            "its checkpoint online only with tril.stopping = \"fixed\" (it replaces early "
            "stopping), got \"validation\"");
  j["variants"]["online"]["tril"] = {{"stopping", "fixed"}};
  EXPECT_NO_THROW(experiment_from_json(j, "grid.toml"));
  j["methods"] = {"bc", "iq-learn", "lstd-mu"};
  EXPECT_NE(parse_error(j).find("variants.online.online_selection.every: method lstd-mu"),
            std::string::npos);
  j["variants"]["online"]["methods"] = {"iq-learn", "bc"};
  EXPECT_NO_THROW(experiment_from_json(j, "grid.toml"));
}

// A trial's online selection starts in its own seed block, in a range that must not overlap the
// demonstrations', evaluation's or held-out episodes' (the start-state rule); end_seed is the
// grid's.
TEST(ExperimentGrid, OnlineSelectionStartsInTheTrialsBlock) {
  json j = base_grid();
  j["methods"] = {"iq-learn", "edm"};
  j["irl"]["online_selection"] = {{"every", 1000}};
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  std::set<uint64_t> starts;
  for (const Cell& cell : expand_grid(c)) {
    const OnlineSelectionSettings o = cell_irl_config(c, cell).online_selection;
    EXPECT_EQ(o.start_seed, cell.seed * kTrialSeedStride + 800'000);
    EXPECT_EQ(o.end_seed, o.start_seed + kOnlineSelectionSeeds);
    starts.insert(o.start_seed);
  }
  EXPECT_EQ(starts.size(), c.seeds.size());  // one range per trial, none shared
  // [850 000, 950 000) reaches the held-out episodes at 900 000.
  j["irl"]["online_selection"]["start_seed"] = 850'000;
  EXPECT_EQ(parse_error(j),
            "grid.toml: start seeds overlap: [900000, 900010) from demos.heldout_seed + "
            "demos.heldout_episodes and [850000, 950000) from irl.online_selection.start_seed + "
            "100000");
  j["irl"]["online_selection"]["start_seed"] = 950'000;
  EXPECT_EQ(parse_error(j),
            "grid.toml: irl.online_selection.start_seed + 100000 = 1050000 passes the trial's seed "
            "block of 1000000");
  j["irl"]["online_selection"]["start_seed"] = 800'000;
  j["irl"]["online_selection"]["end_seed"] = 801'000;
  EXPECT_EQ(parse_error(j),
            "grid.toml: irl: online_selection.end_seed: set per cell by the grid (start_seed + "
            "100000)");
}

// Another method's own table (a default, or [irl.<table>]) does not stale a cell; its own does.
TEST(ExperimentGrid, CellStatusComparesOnlyTheCellsOwnMethodTable) {
  const fs::path out = fresh_dir("cell_status_tables");
  json j = base_grid();
  j["methods"] = {"bc", "edm"};
  const ExperimentConfig c = experiment_from_json(j, "grid.toml");
  for (const Cell& cell : expand_grid(c)) {
    if (cell.seed != 3 || cell.n != 1 || cell.env != "CartPole-v0") continue;
    const fs::path dir = out / cell.relative_dir();
    fs::create_directories(dir);
    write_text_atomically(dir / "eval.json", "{}");
    IrlConfig as_run = irl_settings_as_run(cell_irl_config(c, cell));
    as_run.method_tables["edm"]["steps"] = 123;  // what an older default would have recorded
    write_text_atomically(dir / "config.toml", json_to_toml(to_json_value(as_run)));
    const CellStatus st = cell_status(c, out, cell);
    if (cell.method == "bc") {
      EXPECT_EQ(st.state, CellState::kDone) << st.differs;
    } else {
      EXPECT_EQ(st.state, CellState::kStale);
      EXPECT_EQ(st.differs, "/edm/steps");
    }
  }
  fs::remove_all(out);
}

TEST(ProcessPool, CountsFailuresAndRunsEveryTask) {
  const fs::path dir = fresh_dir("pool");
  std::vector<int> seen;
  const int failed = run_tasks(
      7, 3,
      [&](int i) {
        if (i == 2) throw Error("task two fails");
        if (i == 4) std::abort();  // a crash stays in its child
        write_text_atomically(dir / std::to_string(i), "ok");
        return i != 5;
      },
      [&](int i, bool) { seen.push_back(i); });
  EXPECT_EQ(failed, 3);
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  for (int i : {0, 1, 3, 5, 6}) EXPECT_TRUE(fs::exists(dir / std::to_string(i))) << i;
  // In-process (jobs 1) gives the same count for the same failures.
  EXPECT_EQ(run_tasks(4, 1, [](int i) { return i % 2 == 0; }), 2);
  fs::remove_all(dir);
}

TEST(Cluster, LocalWithoutMpirun) {
  if (launched_by_mpi()) GTEST_SKIP() << "the test binary itself runs under mpirun";
  auto c = make_cluster();
  EXPECT_EQ(c->size(), 1);
  EXPECT_EQ(c->rank(), 0);
  EXPECT_FALSE(c->is_mpi());
  c->barrier();
}

// ---------------------------------------------------------------------------------------------
// End to end: the committed smoke grid through the CLI, once, shared by the tests below.

struct CliResult {
  int code = -1;
  std::string output;
};

CliResult run_cli(const std::string& args, const std::string& prefix = "") {
  const fs::path log =
      fs::temp_directory_path() / fmt::format("batchirl_grid_cli_{}.txt", ::getpid());
  const std::string cmd = fmt::format("cd '{}' && {}'{}' {} > '{}' 2>&1", kRepo.string(), prefix,
                                      BATCHIRL_CLI, args, log.string());
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.output = read_text_file(log);
  fs::remove(log);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class SmokeGrid : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    out_ = new fs::path(fresh_dir("smoke"));
    // Two local processes: the fork path; the MPI test below compares against this run.
    first_ =
        new CliResult(run_cli(fmt::format("experiment experiments/smoke.toml --out '{}' "
                                          "--jobs 2 --quiet",
                                          out_->string())));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*out_);
    delete out_;
    delete first_;
  }
  void SetUp() override { ASSERT_EQ(first_->code, 0) << first_->output; }

  static std::vector<fs::path> eval_files() {
    std::vector<fs::path> files;
    for (const Cell& c : expand_grid(load_experiment(kRepo / "experiments/smoke.toml"))) {
      files.push_back(*out_ / c.relative_dir() / "eval.json");
    }
    return files;
  }

  static fs::path* out_;
  static CliResult* first_;
};
fs::path* SmokeGrid::out_ = nullptr;
CliResult* SmokeGrid::first_ = nullptr;

TEST_F(SmokeGrid, EveryCellHasItsRunAndEvaluation) {
  for (const fs::path& f : eval_files()) {
    ASSERT_TRUE(fs::exists(f)) << f;
    EXPECT_TRUE(fs::exists(f.parent_path() / "result.json")) << f;
    EXPECT_TRUE(fs::exists(f.parent_path() / "config.toml")) << f;
    const json e = json::parse(read_text_file(f));
    EXPECT_EQ(e["eval_episodes"], 5);
    EXPECT_EQ(e["heldout_episodes"], 3);
    EXPECT_EQ(e["demo_episodes"], e["n"]);
    const double r = e["mean_return"], lo = e["random_return"], hi = e["expert_return"];
    EXPECT_GT(hi, lo);
    EXPECT_NEAR(e["normalized_return"].get<double>(), (r - lo) / (hi - lo), 1e-12);
    // Paths in results are relative to the grid directory (no machine paths).
    EXPECT_EQ(e["demos"].get<std::string>().rfind("demos/", 0), 0u) << e["demos"];
    EXPECT_GE(e["test_top1"].get<double>(), 0.0);
    EXPECT_LE(e["test_top1"].get<double>(), 1.0);
    // MountainCar has 3 actions: top-3 cannot tell policies apart, so it is null (not 1).
    ASSERT_TRUE(e.contains("test_top3"));
    EXPECT_TRUE(e["test_top3"].is_null());
    EXPECT_TRUE(e["irl"]["validation_top3"].is_null());
  }
  // Demonstrations recorded once per (env, seed), with the largest size.
  EXPECT_TRUE(fs::exists(*out_ / "demos/MountainCar-v0/seed-0.h5"));
  EXPECT_TRUE(fs::exists(*out_ / "demos/MountainCar-v0/seed-1-heldout.h5"));
  const json meta = json::parse(read_text_file(*out_ / "demos/MountainCar-v0/seed-1.json"));
  EXPECT_EQ(meta["episodes"], 3);
  EXPECT_EQ(meta["rule"]["demo_start_seed"], 1'000'000);
  EXPECT_EQ(meta["rule"]["heldout_start_seed"], 1'900'000);
  // No temporary directory left behind.
  for (const auto& entry : fs::recursive_directory_iterator(*out_)) {
    EXPECT_EQ(entry.path().filename().string().find(".partial"), std::string::npos) << entry.path();
  }
}

TEST_F(SmokeGrid, SummaryMatchesHandComputation) {
  // Group the eval.json values by (n, method) and compute mean and standard error by hand.
  std::map<std::pair<int, std::string>, std::vector<json>> groups;
  for (const fs::path& f : eval_files()) {
    const json e = json::parse(read_text_file(f));
    groups[{e["n"].get<int>(), e["method"].get<std::string>()}].push_back(e);
  }
  std::istringstream csv(read_text_file(*out_ / "summary.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(
      line,
      "env,n,method,cells,normalized_mean,normalized_se,return_mean,return_se,test_top1_mean,"
      "test_top1_se,test_top3_mean,test_top3_se,variant,stop_reasons,mean_iterations,returned_pi0,"
      "value_error_mean,value_error_se");
  int rows = 0;
  std::vector<std::string> order;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line + ",");  // so that an empty last field is read
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 18u) << line;
    EXPECT_EQ(f[0], "MountainCar-v0");
    order.push_back(f[1] + " " + f[2]);
    const auto& cells = groups.at({std::stoi(f[1]), f[2]});
    ASSERT_EQ(std::stoi(f[3]), 2);
    ASSERT_EQ(cells.size(), 2u);
    int col = 4;
    for (const char* key : {"normalized_return", "mean_return", "test_top1"}) {
      const double a = cells[0][key], b = cells[1][key];
      const double mean = (a + b) / 2;
      // Two values: sample sd = |a − b| / √2, standard error = sd / √2 = |a − b| / 2.
      const double se = std::abs(a - b) / 2;
      EXPECT_NEAR(std::stod(f[col]), mean, 1e-12 * (1 + std::abs(mean))) << key << ": " << line;
      EXPECT_NEAR(std::stod(f[col + 1]), se, 1e-12 * (1 + se)) << key << ": " << line;
      col += 2;
    }
    // Value error (Definition 2), the last two columns.
    {
      const double a = cells[0]["value_error"], b = cells[1]["value_error"];
      EXPECT_NEAR(std::stod(f[16]), (a + b) / 2, 1e-12 * (1 + std::abs(a + b))) << line;
      EXPECT_NEAR(std::stod(f[17]), std::abs(a - b) / 2, 1e-12 * (1 + std::abs(a - b))) << line;
    }
    // Top-3 is undefined in every MountainCar cell: empty fields.
    EXPECT_EQ(f[10], "") << line;
    EXPECT_EQ(f[11], "") << line;
    // What the loop did, counted by hand; no variant axis.
    EXPECT_EQ(f[12], "") << line;
    std::map<std::string, int> reasons;
    int loop = 0, iterations = 0, pi0 = 0;
    for (const json& e : cells) {
      const std::string reason = e["irl"]["stop_reason"];
      ++reasons[reason];
      if (reason == "n/a") continue;
      ++loop;
      iterations += e["irl"]["iterations"].get<int>();
      pi0 += e["irl"]["chosen"] == 0 || e["irl"]["iterations"] == 0;
    }
    std::string expected_reasons;
    for (const auto& [reason, count] : reasons) {
      expected_reasons +=
          fmt::format("{}{}:{}", expected_reasons.empty() ? "" : ";", reason, count);
    }
    EXPECT_EQ(f[13], expected_reasons) << line;
    EXPECT_EQ(f[14], loop ? fmt::format("{}", iterations / static_cast<double>(loop)) : "") << line;
    EXPECT_EQ(f[15], loop ? std::to_string(pi0) : "") << line;
    EXPECT_EQ(f[2] == "tril+dsfn", loop == 2) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 6);
  // Grid order: sizes ascending, methods as listed in the file.
  EXPECT_EQ(order, (std::vector<std::string>{"1 tril+dsfn", "1 tril", "1 bc", "3 tril+dsfn",
                                             "3 tril", "3 bc"}));
}

TEST_F(SmokeGrid, FigureFilesArePngAndSvg) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) GTEST_SKIP() << "no gnuplot";
  const std::string png = read_text_file(*out_ / "figure.png");
  ASSERT_GT(png.size(), 2000u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const std::string svg = read_text_file(*out_ / "figure.svg");
  ASSERT_GT(svg.size(), 2000u);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  for (const char* text :
       {"MountainCar-v0", "tril+dsfn", "bc", "demonstration episodes", "normalised return"}) {
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  }
  for (const auto& entry : fs::directory_iterator(*out_)) {  // no temporary file left
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

TEST_F(SmokeGrid, RerunSkipsDoneCellsAndRedoesADeletedOne) {
  const std::string summary = read_text_file(*out_ / "summary.csv");
  const std::vector<fs::path> files = eval_files();
  std::map<fs::path, struct stat> before;
  for (const fs::path& f : files) ::stat(f.c_str(), &before[f]);
  const fs::path victim = files[7].parent_path();  // 3 episodes, tril+dsfn, seed 1
  fs::remove_all(victim);
  // A cell recorded with another setting (as by a batchirl whose default differed) is stale.
  const fs::path stale = files[1].parent_path();  // 1 episode, tril+dsfn, seed 1
  std::string toml = read_text_file(stale / "config.toml");
  const std::size_t at = toml.find("contrast = \"auto\"");
  ASSERT_NE(at, std::string::npos) << toml;
  toml.replace(at, std::string("contrast = \"auto\"").size(), "contrast = \"uniform\"");
  write_text_atomically(stale / "config.toml", toml);
  const CliResult again =
      run_cli(fmt::format("experiment experiments/smoke.toml --out '{}' --quiet", out_->string()));
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("12 cells: 2 run, 10 done before"), std::string::npos)
      << again.output;
  EXPECT_NE(again.output.find("was made with other settings (/al/contrast); running it again"),
            std::string::npos)
      << again.output;
  EXPECT_NE(read_text_file(stale / "config.toml").find("contrast = \"auto\""), std::string::npos);
  for (const fs::path& f : files) {
    struct stat now;
    ASSERT_EQ(::stat(f.c_str(), &now), 0) << f;
    if (f.parent_path() == victim || f.parent_path() == stale) continue;
    EXPECT_EQ(now.st_ino, before[f].st_ino) << f << " was rewritten";
    EXPECT_EQ(now.st_mtim.tv_nsec, before[f].st_mtim.tv_nsec) << f;
  }
  // Deterministic: the redone cell gives the same numbers, so the summary is unchanged.
  EXPECT_EQ(read_text_file(*out_ / "summary.csv"), summary);

  // `batchirl report DIR` alone writes the same summary.
  fs::remove(*out_ / "summary.csv");
  const CliResult rep = run_cli(fmt::format("report '{}'", out_->string()));
  ASSERT_EQ(rep.code, 0) << rep.output;
  EXPECT_EQ(read_text_file(*out_ / "summary.csv"), summary);
}

TEST_F(SmokeGrid, MpiTwoRanksGiveTheLocalSummary) {
  if (!mpi_built()) GTEST_SKIP() << "built without BATCHIRL_WITH_MPI";
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "no mpirun";
  const fs::path out = fresh_dir("smoke_mpi");
  const CliResult r =
      run_cli(fmt::format("experiment experiments/smoke.toml --out '{}' --quiet", out.string()),
              "mpirun --allow-run-as-root --oversubscribe -n 2 ");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("by rank 0 of 2"), std::string::npos) << r.output;
  EXPECT_EQ(read_text_file(out / "summary.csv"), read_text_file(*out_ / "summary.csv"));
  fs::remove_all(out);
}

TEST(ExperimentCli, BadGridFilesExitTwoBeforeRunningAnything) {
  const fs::path dir = fresh_dir("bad_grids");
  const std::map<std::string, std::string> cases = {
      {"envs = [\"Nope-v0\"]\nsizes = [1]\nmethods = [\"bc\"]\nseeds = [0]\n",
       "envs[0]: unknown environment 'Nope-v0'"},
      {"envs = [\"MountainCar-v0\"]\nsizes = [1]\nmethods = [\"bc\", \"sorcery\"]\nseeds = [0]\n",
       "methods[1]: "},
      {"envs = []\nsizes = [1]\nmethods = [\"bc\"]\nseeds = [0]\n", "envs: must not be empty"},
      {"envs = [\"MountainCar-v0\"]\nsizes = [0, 10]\nmethods = [\"bc\"]\nseeds = [0]\n",
       "sizes[0]: must be in"},
      {"envs = [\"MountainCar-v0\"]\nsizes = [1\n", "line"},
  };
  int k = 0;
  for (const auto& [text, message] : cases) {
    const fs::path file = dir / fmt::format("bad{}.toml", k++);
    write_text_atomically(file, text);
    const fs::path out = dir / "out";
    const CliResult r =
        run_cli(fmt::format("experiment '{}' --out '{}'", file.string(), out.string()));
    EXPECT_EQ(r.code, 2) << text << r.output;
    EXPECT_NE(r.output.find("batchirl: error: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(file.string()), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << "something ran for: " << text;
  }
  const CliResult none = run_cli(fmt::format("report '{}'", dir.string()));
  EXPECT_EQ(none.code, 2) << none.output;
  EXPECT_NE(none.output.find("no eval.json"), std::string::npos) << none.output;
  fs::remove_all(dir);
}

// Reward transfer and variants end to end, tiny: CartPole-v0, 1 episode, tril+dsfn (learns a
// reward) and bc (does not) × two variants, transfer of 2000 DQN steps and 2 evaluation episodes.
TEST(ExperimentCli, TransferAndVariantsEndToEnd) {
  const fs::path dir = fresh_dir("grid_transfer");
  const std::string grid =
      "envs = [\"CartPole-v0\"]\nsizes = [1]\nmethods = [\"tril+dsfn\", \"bc\"]\nseeds = [2]\n"
      "[demos]\nheldout_episodes = 2\n[eval]\nepisodes = 2\n"
      "[transfer]\nrewards = [\"learned\", \"random\", \"zero\"]\nepisodes = 2\nsteps = 2000\n"
      "[irl.tril]\nmax_iterations = 200\neval_every = 100\n"
      "[irl.dsfn]\nmax_iterations = 100\neval_every = 100\n"
      "[irl.dqn]\nmax_iterations = 100\nval_check_every = 100\n"
      "[irl.al]\nmax_iterations = 1\n"
      "[variants.loop]\nal.margin_tolerance = 0.0\n"
      "[variants.thesis]\n";
  write_text_atomically(dir / "grid.toml", grid);
  const fs::path out = dir / "out";
  const CliResult r = run_cli(fmt::format("experiment '{}' --out '{}' --jobs 2 --quiet",
                                          (dir / "grid.toml").string(), out.string()));
  ASSERT_EQ(r.code, 0) << r.output;

  const json loop =
      json::parse(read_text_file(out / "CartPole-v0/1/tril+dsfn@loop/seed-2/eval.json"));
  EXPECT_EQ(loop["variant"], "loop");
  EXPECT_EQ(loop["irl"]["stop_reason"], "max_iterations");  // margin 0: the loop ran
  EXPECT_EQ(loop["irl"]["iterations"], 1);
  // Every π_i rolled out after the fact on the cell's evaluation starts: π0 and π1, and the
  // returned one's return is the cell's own (same starts, same rule).
  ASSERT_TRUE(loop.contains("iterations")) << loop.dump();
  ASSERT_EQ(loop["iterations"].size(), 2u) << loop["iterations"].dump();
  int chosen_rows = 0;
  for (const json& it : loop["iterations"]) {
    EXPECT_TRUE(it.contains("normalized_return")) << it.dump();
    EXPECT_TRUE(it.contains("test_top1")) << it.dump();
    if (it["chosen"].get<bool>()) {
      ++chosen_rows;
      EXPECT_EQ(it["mean_return"].get<double>(), loop["mean_return"].get<double>()) << it.dump();
      EXPECT_EQ(it["test_top1"], loop["test_top1"]) << it.dump();
    }
  }
  EXPECT_EQ(chosen_rows, loop["irl"]["chosen"].get<int>() >= 0 ? 1 : 0);
  EXPECT_EQ(loop["iterations"][0]["iteration"], 0);
  ASSERT_TRUE(loop.contains("transfer")) << loop.dump();
  for (const char* kind : {"learned", "random", "zero"}) {
    const json& t = loop["transfer"][kind];
    for (const char* key : {"mean_return", "std_return", "normalized_return", "steps", "seconds"})
      EXPECT_TRUE(t.contains(key)) << kind << " " << key;
    EXPECT_EQ(t["steps"], 2000) << kind;
    EXPECT_EQ(t["seed"], 2'700'000) << kind;                 // trial 2's block + transfer.seed
    EXPECT_GT(t["mean_return"].get<double>(), 0.0) << kind;  // CartPole: ≥ 1 per episode
  }
  const json bc = json::parse(read_text_file(out / "CartPole-v0/1/bc@thesis/seed-2/eval.json"));
  EXPECT_FALSE(bc.contains("transfer"));    // bc learns no reward
  EXPECT_FALSE(bc.contains("iterations"));  // nor has a loop
  EXPECT_EQ(bc["variant"], "thesis");
  EXPECT_TRUE(fs::exists(out / "CartPole-v0/1/tril+dsfn@thesis/seed-2/eval.json"));
  EXPECT_TRUE(fs::exists(out / "CartPole-v0/1/bc@loop/seed-2/eval.json"));

  const std::string csv = read_text_file(out / "summary.csv");
  EXPECT_NE(csv.find(",variant,stop_reasons,mean_iterations,returned_pi0,"
                     "transfer_learned_normalized_mean,transfer_learned_normalized_se,"
                     "transfer_random_normalized_mean,transfer_random_normalized_se,"
                     "transfer_zero_normalized_mean,transfer_zero_normalized_se,"
                     "value_error_mean,value_error_se\n"),
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find(",loop,max_iterations:1,1,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",thesis,n/a:1,,,,,,,,,0,0\n"), std::string::npos) << csv;  // bc@thesis
  const std::string md = read_text_file(out / "summary.md");
  EXPECT_NE(md.find("| variant |"), std::string::npos) << md;
  EXPECT_NE(md.find("transfer zero"), std::string::npos) << md;
  const json record = json::parse(read_text_file(out / "experiment.json"));
  EXPECT_EQ(record["variants"]["loop"], json({{"al", {{"margin_tolerance", 0.0}}}}));
  EXPECT_EQ(record["shared"]["transfer"]["steps"], 2000);

  // A variant name keeps its meaning in an output directory; a new variant may join.
  write_text_atomically(dir / "changed.toml",
                        grid.substr(0, grid.find("[variants.loop]")) +
                            "[variants.loop]\nal.margin_tolerance = 0.2\n[variants.thesis]\n");
  const CliResult changed = run_cli(fmt::format("experiment '{}' --out '{}' --quiet",
                                                (dir / "changed.toml").string(), out.string()));
  EXPECT_EQ(changed.code, 2) << changed.output;
  EXPECT_NE(changed.output.find("variant 'loop' was run with other settings"), std::string::npos)
      << changed.output;
  fs::remove_all(dir);
}

// [ope]: every cell's policy evaluated off-policy on the trial's held-out expert episodes, next to
// the truth the grid measured (its simulator rollouts' discounted return); WIS where the run has a
// π0 (tril), its reason where it has none (random); summary.csv gains the OPE columns.
TEST(ExperimentCli, OpeColumnBesideTheTruth) {
  const fs::path dir = fresh_dir("grid_ope");
  const std::string grid =
      "envs = [\"CartPole-v0\"]\nsizes = [1]\nmethods = [\"tril\", \"random\"]\nseeds = [1]\n"
      "[demos]\nheldout_episodes = 2\n[eval]\nepisodes = 3\n"
      "[ope]\nestimators = [\"fqe\", \"wis\"]\niterations = 300\n"
      "[irl.tril]\nmax_iterations = 200\neval_every = 100\n";
  write_text_atomically(dir / "grid.toml", grid);
  const fs::path out = dir / "out";
  const CliResult r = run_cli(fmt::format("experiment '{}' --out '{}' --quiet",
                                          (dir / "grid.toml").string(), out.string()));
  ASSERT_EQ(r.code, 0) << r.output;
  const json tril = json::parse(read_text_file(out / "CartPole-v0/1/tril/seed-1/eval.json"));
  ASSERT_TRUE(tril.contains("ope")) << tril.dump();
  for (const char* est : {"fqe", "wis"}) {
    const json& o = tril["ope"][est];
    ASSERT_TRUE(o.contains("estimate")) << o.dump();
    EXPECT_EQ(o["data"], "held-out expert episodes");
    EXPECT_EQ(o["truth"], tril["discounted_return"]);
    EXPECT_DOUBLE_EQ(o["error"].get<double>(),
                     o["estimate"].get<double>() - tril["discounted_return"].get<double>());
    EXPECT_EQ(o["episodes"], 2);
    // The batch's coverage: TRIL's π0 is its behaviour model, which supports TRIL's own actions.
    EXPECT_DOUBLE_EQ(o["support_share"].get<double>(),
                     o["behaviour_supported_share"].get<double>());
    EXPECT_GT(o["support_share"].get<double>(), 0.99);
  }
  const json random = json::parse(read_text_file(out / "CartPole-v0/1/random/seed-1/eval.json"));
  EXPECT_TRUE(random["ope"]["fqe"].contains("estimate"));
  // No π0: the logged-action share alone (the uniform policy, acting as it samples, puts 1/2 on
  // each action, so exactly 0.5 on the logged one).
  EXPECT_TRUE(random["ope"]["fqe"]["behaviour_supported_share"].is_null());
  EXPECT_DOUBLE_EQ(random["ope"]["fqe"]["support_share"].get<double>(), 0.5);
  EXPECT_FALSE(random["ope"]["wis"].contains("estimate"));  // no π0: WIS has no behaviour
  EXPECT_TRUE(random["ope"]["wis"]["error"].is_string());
  const std::string csv = read_text_file(out / "summary.csv");
  EXPECT_NE(csv.find(",value_error_mean,value_error_se,ope_fqe_mean,ope_fqe_se,"
                     "ope_fqe_abs_error_mean,ope_fqe_abs_error_se,ope_wis_mean"),
            std::string::npos)
      << csv;

  write_text_atomically(dir / "bad.toml", grid + "[ope.x]\n");
  EXPECT_EQ(run_cli(fmt::format("experiment '{}' --out '{}' --quiet", (dir / "bad.toml").string(),
                                (dir / "o2").string()))
                .code,
            2);
  std::string bad = grid;
  bad.replace(bad.find("\"fqe\", \"wis\""), 12, "\"fqe\", \"dr\"");
  write_text_atomically(dir / "bad2.toml", bad);
  const CliResult b2 = run_cli(fmt::format("experiment '{}' --out '{}' --quiet",
                                           (dir / "bad2.toml").string(), (dir / "o3").string()));
  EXPECT_EQ(b2.code, 2);
  EXPECT_NE(b2.output.find("ope.estimators[1]: unknown 'dr'"), std::string::npos) << b2.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
