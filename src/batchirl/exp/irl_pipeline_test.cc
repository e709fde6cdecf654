#include "batchirl/exp/irl_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <vector>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/data/io.h"
#include "batchirl/data/test_util.h"
#include "batchirl/il/tril.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/action_match.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test_util::small_config;
Dataset demos(int n) { return test_util::lean_demos(n); }

fs::path absent_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("batchirl_irl_" + name);
  fs::remove_all(d);
  return d;
}

TEST(IrlPipelineTest, BadConfigurationsGetClearErrors) {
  EXPECT_THROW(find_method("gail"), Error);
  fs::path dir = absent_dir("bad");
  fs::create_directories(dir);
  auto config_error = [&](const std::string& text) -> std::string {
    write_text_atomically(dir / "c.toml", text);
    try {
      load_irl_config(dir / "c.toml");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(config_error("method = \"nope\"\n").find("unknown method"), std::string::npos);
  EXPECT_NE(config_error("[tril]\nlambda = -1.0\n").find("lambda"), std::string::npos);
  EXPECT_NE(config_error("[dsfn]\nbatchsize = 3\n").find("batchsize"), std::string::npos);
  EXPECT_NE(config_error("[al]\nfinal_policy = \"worst\"\n").find("final_policy"),
            std::string::npos);
  EXPECT_NE(config_error("train_fraction = 1.5\n").find("train_fraction"), std::string::npos);
  EXPECT_NE(config_error("test_fraction = 1.0\n").find("c.toml: test_fraction"), std::string::npos);
  EXPECT_NE(config_error("test_fraction = -0.1\n").find("test_fraction"), std::string::npos);
  EXPECT_EQ(config_error("test_fraction = 0.2\n"), "");
  EXPECT_NE(
      config_error("[dsfn]\ngamma = 0.9\n").find("c.toml: gamma: dsfn.gamma 0.9, dqn.gamma 0.99"),
      std::string::npos);
  EXPECT_EQ(config_error("[dsfn]\ngamma = 0.9\n[dqn]\ngamma = 0.9\n[baseline.lstd]\ngamma = 0.9\n"),
            "");
  EXPECT_NE(config_error("seed = [1\n").find("c.toml: line"), std::string::npos);
  // An empty dataset, and continuous actions.
  Dataset empty = demos(1).empty_like();
  EXPECT_THROW(run_irl(empty, "empty", small_config(), dir / "run"), Error);
  fs::remove_all(dir);
}
TEST(IrlPipelineTest, CliRunsAndRejectsBadInput) {
  fs::path dir = absent_dir("cli");
  fs::create_directories(dir);
  save_dataset(dir / "d.h5", demos(2));
  write_text_atomically(dir / "c.toml", "quiet = true\n[tril]\nmax_iterations = 500\n");
  const std::string cli = BATCHIRL_CLI;
  auto code = [&](const std::string& args) {
    int status = std::system((cli + " " + args + " > /dev/null 2>&1").c_str());
    return WEXITSTATUS(status);
  };
  const std::string data = (dir / "d.h5").string(), run = (dir / "run").string();
  EXPECT_EQ(code("irl --data " + data + " --method tril --config " + (dir / "c.toml").string() +
                 " --out " + run),
            0);
  EXPECT_EQ(code("eval --env CartPole-v0 --run " + run + " --episodes 3 --json"), 0);
  EXPECT_EQ(code("irl --data " + data + " --method gail --out " + (dir / "x").string()), 2);
  EXPECT_EQ(code("irl --data " + (dir / "missing.h5").string() + " --out " + (dir / "x").string()),
            2);
  // A CartPole policy does not fit MountainCar.
  EXPECT_EQ(code("eval --env MountainCar-v0 --run " + run + " --episodes 3"), 2);
  EXPECT_EQ(code("eval --env CartPole-v0 --run " + (dir / "x").string()), 2);
  EXPECT_FALSE(fs::exists(dir / "x" / "result.json"));
  fs::remove_all(dir);
}
TEST(IrlPipelineTest, BadBaselineConfigurationsGetClearErrors) {
  fs::path dir = absent_dir("bad_baseline");
  fs::create_directories(dir);
  auto config_error = [&](const std::string& text) -> std::string {
    write_text_atomically(dir / "c.toml", text);
    try {
      load_irl_config(dir / "c.toml");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(config_error("[baseline]\nfeatures = \"pixels\"\n").find("baseline.features"),
            std::string::npos);
  EXPECT_NE(config_error("[baseline]\npi0 = \"dqn\"\n").find("baseline.pi0"), std::string::npos);
  EXPECT_NE(config_error("[baseline.lstd]\ngamma = 1.0\n").find("baseline.lstd.gamma"),
            std::string::npos);
  EXPECT_NE(config_error("[baseline.scirl]\nmargin = 0.0\n").find("margin"), std::string::npos);
  EXPECT_NE(config_error("[baseline.scirl]\nnon_expert_mu = \"x\"\n").find("non_expert_mu"),
            std::string::npos);
  EXPECT_NE(config_error("[baseline]\nridge = 1.0\n").find("ridge"), std::string::npos);
  EXPECT_EQ(config_error("method = \"scirl\"\n[baseline.scirl]\nnon_expert_mu = \"lstd\"\n"), "");
  fs::remove_all(dir);
}
TEST(IrlPipelineTest, CliEvaluatesBaselineRunDirectories) {
  fs::path dir = absent_dir("cli_baselines");
  fs::create_directories(dir);
  save_dataset(dir / "d.h5", demos(2));
  write_text_atomically(
      dir / "c.toml", "quiet = true\n[tril]\nmax_iterations = 300\n[dqn]\nmax_iterations = 300\n");
  const std::string cli = BATCHIRL_CLI;
  auto run = [&](const std::string& args) {
    std::string out_file = (dir / "out.txt").string();
    int status = std::system((cli + " " + args + " > " + out_file + " 2>&1").c_str());
    return std::make_pair(WEXITSTATUS(status), read_text_file(out_file));
  };
  const std::string data = (dir / "d.h5").string(), config = (dir / "c.toml").string();
  for (const char* m : {"scirl", "random"}) {
    const std::string rd = (dir / m).string();
    EXPECT_EQ(run(std::string("irl --data ") + data + " --method " + m + " --config " + config +
                  " --out " + rd)
                  .first,
              0)
        << m;
    auto [code, text] = run("eval --env CartPole-v0 --run " + rd + " --episodes 3 --json");
    ASSERT_EQ(code, 0) << m << ": " << text;
    json j = json::parse(text);
    // The random baseline is rolled out by sampling, exactly as eval's random reference.
    if (std::string(m) == "random") {
      EXPECT_EQ(j["mean_return"], j["random_return"]);
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl

namespace batchirl {
namespace {

// What a method was handed, recorded by a test-only method that returns a constant policy.
struct Seen {
  int episodes = -1;
  int64_t transitions = -1, split_transitions = -1, test_transitions = -1;
  std::size_t test_ids = 99;
};
Seen seen;

MethodResult run_spy(const MethodContext& ctx) {
  seen.episodes = ctx.data.num_episodes();
  seen.transitions = ctx.data.num_transitions();
  seen.split_transitions =
      ctx.split.train.num_transitions() + ctx.split.validation.num_transitions();
  seen.test_transitions = ctx.split.test.num_transitions();
  seen.test_ids = ctx.split.test_episodes.size();
  MethodResult r;
  r.final_policy =
      std::make_shared<test_util::ConstantPolicy>(ctx.data.obs_dim(), ctx.data.num_actions, 1);
  r.final_policy_record = {{"kind", "spy"}};
  return r;
}

const bool spy_registered =
    register_method({.name = "split-spy-test", .summary = "test only", .run = run_spy});

TEST(IrlPipelineTest, TheMethodNeverSeesTheTestEpisodes) {
  ASSERT_TRUE(spy_registered);
  const fs::path dir = absent_dir("test_split");
  const Dataset data = demos(10);
  IrlConfig c = small_config();
  c.method = "split-spy-test";
  c.test_fraction = 0.3;
  run_irl(data, "d", c, dir);
  const json result = json::parse(read_text_file(dir / "result.json"));
  const auto train = result.at("train_episodes").get<std::vector<int>>();
  const auto validation = result.at("validation_episodes").get<std::vector<int>>();
  const auto test = result.at("test_episodes").get<std::vector<int>>();
  EXPECT_EQ(test.size(), 3u);
  EXPECT_EQ(train.size() + validation.size(), 7u);
  std::vector<int> all = train;
  all.insert(all.end(), validation.begin(), validation.end());
  all.insert(all.end(), test.begin(), test.end());
  std::sort(all.begin(), all.end());
  EXPECT_EQ(all, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));  // disjoint, covering
  // The method got train ∪ validation only: its dataset, its split, no test set.
  const Dataset held = data.subset(test);
  EXPECT_EQ(seen.episodes, 7);
  EXPECT_EQ(seen.transitions, data.num_transitions() - held.num_transitions());
  EXPECT_EQ(seen.split_transitions, seen.transitions);
  EXPECT_EQ(seen.test_transitions, 0);
  EXPECT_EQ(seen.test_ids, 0u);
  // Test top-k of the returned policy on the test episodes alone; top-3 undefined on 2 actions.
  const test_util::ConstantPolicy one(4, 2, 1);
  EXPECT_EQ(result.at("test_top1").get<double>(), top_k_match(one, held, 1).value());
  EXPECT_TRUE(result.at("test_top3").is_null());
  EXPECT_EQ(result.at("validation_top1").get<double>(),
            top_k_match(one, data.subset(validation), 1).value());

  // No test set (the default): the method gets the whole dataset, test top-k is null.
  c.test_fraction = 0.0;
  run_irl(data, "d", c, dir);
  const json none = json::parse(read_text_file(dir / "result.json"));
  EXPECT_TRUE(none.at("test_episodes").empty());
  EXPECT_TRUE(none.at("test_top1").is_null());
  EXPECT_EQ(seen.transitions, data.num_transitions());
  // Too few episodes for a test set: an error before the run directory is written.
  c.test_fraction = 0.3;
  const fs::path small = absent_dir("test_split_small");
  try {
    run_irl(demos(2), "d2", c, small);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("test_fraction 0.3 needs at least 3 episodes"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(small));
  fs::remove_all(dir);
}

TEST(IrlPipelineTest, CliEvalLabelsTheHeldOutSetAndUsesTheRunsGamma) {
  const fs::path dir = absent_dir("cli_labels");
  fs::create_directories(dir);
  save_dataset(dir / "d.h5", demos(4));
  const std::string cli = BATCHIRL_CLI, data = (dir / "d.h5").string();
  auto run = [&](const std::string& args) {
    const std::string out_file = (dir / "out.txt").string();
    const int status = std::system((cli + " " + args + " > " + out_file + " 2>/dev/null").c_str());
    EXPECT_EQ(WEXITSTATUS(status), 0) << args;
    return read_text_file(out_file);
  };
  write_text_atomically(dir / "test.toml", "quiet = true\ntest_fraction = 0.25\n");
  write_text_atomically(dir / "plain.toml",
                        "quiet = true\n[dqn]\ngamma = 0.9\n[dsfn]\ngamma = 0.9\n"
                        "[baseline.lstd]\ngamma = 0.9\n");
  const std::string with_test = (dir / "with_test").string(), plain = (dir / "plain").string();
  run("irl --data " + data + " --method random --config " + (dir / "test.toml").string() +
      " --out " + with_test);
  run("irl --data " + data + " --method random --config " + (dir / "plain.toml").string() +
      " --out " + plain);
  const fs::path expert =
      fs::path(BATCHIRL_TEST_DATA) / "../../models/experts/CartPole-v0/model.h5";
  const std::string eval =
      "eval --env CartPole-v0 --episodes 2 --json --expert " + expert.string() + " ";
  // A run with test episodes: top-k on them, named test; the run's gamma (default 0.99).
  const json t = json::parse(run(eval + "--run " + with_test));
  EXPECT_TRUE(t.at("test_top1").is_number()) << t.dump();
  EXPECT_FALSE(t.contains("validation_top1"));
  EXPECT_EQ(t.at("heldout_episodes"), 1);
  EXPECT_EQ(t.at("gamma"), 0.99);
  EXPECT_TRUE(t.at("value_error").is_number());
  // Without: the validation episodes, named validation; the run's gamma 0.9.
  const json v = json::parse(run(eval + "--run " + plain));
  EXPECT_TRUE(v.at("validation_top1").is_number()) << v.dump();
  EXPECT_FALSE(v.contains("test_top1"));
  EXPECT_EQ(v.at("gamma"), 0.9);
  // --demos is the test set; --gamma wins over the run's.
  const json d = json::parse(run(eval + "--run " + plain + " --demos " + data + " --gamma 0.5"));
  EXPECT_TRUE(d.at("test_top1").is_number());
  EXPECT_EQ(d.at("heldout_episodes"), 4);
  EXPECT_EQ(d.at("gamma"), 0.5);
  fs::remove_all(dir);
}

TEST(IrlPipelineTest, DiscreteMethodsRejectContinuousActions) {
  Dataset box;
  box.env_id = "Box-test";
  box.action_kind = ActionKind::kContinuous;
  Episode e;
  e.observations = RowMatrixF::Zero(3, 2);
  e.next_observations = RowMatrixF::Zero(3, 2);
  e.continuous_actions = RowMatrixF::Constant(3, 1, 0.5f);
  e.rewards = {0, 0, 0};
  e.truncated = true;
  box.append_episode(e);
  const fs::path out = fs::temp_directory_path() / "batchirl_irl_box";
  fs::remove_all(out);
  // bc is not among them: it regresses Box actions (methods/bc_method_test.cc).
  for (const std::string m : {"tril+dsfn", "tril", "lstd-mu", "scirl", "random"}) {
    IrlConfig c = small_config();
    c.method = m;
    try {
      run_irl(box, "box.h5", c, out);
      ADD_FAILURE() << m << ": no error";
    } catch (const Error& err) {
      EXPECT_NE(std::string(err.what()).find("box.h5: method " + m + " needs discrete actions"),
                std::string::npos)
          << err.what();
    }
    EXPECT_FALSE(fs::exists(out / "config.toml"));  // nothing written
  }
}

// One action: nothing to imitate, and top-1 could not tell policies apart.
TEST(IrlPipelineTest, OneActionDataIsRejected) {
  Dataset one;
  one.env_id = "One-test";
  one.num_actions = 1;
  Episode e;
  e.observations = RowMatrixF::Zero(3, 2);
  e.next_observations = RowMatrixF::Zero(3, 2);
  e.actions = {0, 0, 0};
  e.rewards = {0, 0, 0};
  e.truncated = true;
  one.append_episode(e);
  const fs::path out = fs::temp_directory_path() / "batchirl_irl_one_action";
  fs::remove_all(out);
  IrlConfig c = small_config();
  c.method = "random";
  try {
    run_irl(one, "one.h5", c, out);
    ADD_FAILURE() << "no error";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what())
                  .find("one.h5: the dataset has 1 discrete action(s); imitation needs at least 2"),
              std::string::npos)
        << err.what();
  }
  EXPECT_FALSE(fs::exists(out / "config.toml"));
}

}  // namespace
}  // namespace batchirl

namespace batchirl {
namespace {

// experiments/irl-defaults.toml claims to list every setting with its default: hold it to that.
TEST(IrlPipelineTest, IrlDefaultsFileListsEverySettingWithItsDefault) {
  const fs::path file = fs::path(BATCHIRL_TEST_DATA) / "../../experiments/irl-defaults.toml";
  json listed = load_toml_as_json(file);
  const IrlConfig config;
  json defaults = to_json_value(config);
  for (const auto& [table, value] : config.method_tables.items()) defaults.erase(table);
  // Key sets equal (nothing missing, nothing extra) and every value the default.
  EXPECT_EQ(listed.dump(), defaults.dump());
}

// (s, a)-only data: the methods that read no s' run on it (bc to the same policy as with s');
// every other one is a one-line error before anything is written.
TEST(IrlPipelineTest, SaOnlyDataRunsTheMethodsThatNeedNoNextObservations) {
  const Dataset full = demos(3);
  const Dataset sa = without_next_observations(full);
  const fs::path out = absent_dir("sa_only");
  for (const std::string m :
       {"tril+dsfn", "tril", "lstd-mu", "scirl", "iq-learn", "rcal", "avril", "valuedice"}) {
    IrlConfig c = small_config();
    c.method = m;
    try {
      run_irl(sa, "sa.h5", c, out / m);
      ADD_FAILURE() << m << ": no error";
    } catch (const Error& err) {
      EXPECT_EQ(std::string(err.what()),
                "sa.h5: method " + m +
                    " needs next observations (s'), the dataset has none (an (s, a)-only "
                    "dataset; bc, edm and random run on one)");
    }
    EXPECT_FALSE(fs::exists(out / m / "config.toml"));
  }
  IrlConfig c = small_config();
  c.method = "bc";
  run_irl(sa, "sa.h5", c, out / "bc-sa");
  run_irl(full, "full.h5", c, out / "bc-full");
  const auto a = load_run_policy(out / "bc-sa"), b = load_run_policy(out / "bc-full");
  RowMatrixF pa, pb;
  a->probabilities(full.observations, pa);
  b->probabilities(full.observations, pb);
  EXPECT_TRUE(pa == pb);
  c.method_tables["edm"]["steps"] = 200;
  c.method_tables["edm"]["eval_every"] = 100;
  for (const std::string m : {"edm", "random"}) {
    c.method = m;
    EXPECT_NO_THROW(run_irl(sa, "sa.h5", c, out / m)) << m;
    EXPECT_TRUE(fs::exists(out / m / "result.json")) << m;
  }
  fs::remove_all(out);
}

using batchirl::testing::error_from;

// result.json's "online_selection" of a run selecting every 200 of 600 steps: not batch, three
// evaluations, and the chosen step the last one of the highest return, whose return is recorded.
void expect_online_record(const json& o) {
  EXPECT_EQ(o["batch"], false);
  EXPECT_EQ(o["steps"], json({200, 400, 600}));
  const std::vector<double> returns = o["mean_returns"].get<std::vector<double>>();
  ASSERT_EQ(returns.size(), 3u);
  std::size_t best = 0;
  for (std::size_t i = 0; i < returns.size(); ++i)
    if (returns[i] >= returns[best]) best = i;
  EXPECT_EQ(o["selected_step"], 200 * static_cast<int>(best + 1));
  EXPECT_EQ(o["selected_return"].get<double>(), returns[best]);
}

// [online_selection] (not batch): the returned network is the checkpoint with the best return in
// the simulator, result.json says so with every evaluation, and a run that cannot select online is
// refused before anything is written.
TEST(IrlPipelineTest, OnlineSelectionReturnsTheBestRatedCheckpointAndSaysItIsNotBatch) {
  const Dataset data = demos(3);
  const fs::path out = absent_dir("online_selection");
  IrlConfig c = small_config();
  c.method = "iq-learn";
  c.method_tables["iq_learn"]["steps"] = 600;
  c.method_tables["iq_learn"]["eval_every"] = 200;
  c.online_selection.every = 200;
  c.online_selection.episodes = 2;
  run_irl(data, "d.h5", c, out / "on");
  const json r = json::parse(read_text_file(out / "on" / "result.json"));
  ASSERT_TRUE(r.contains("online_selection"));
  const json& o = r["online_selection"];
  expect_online_record(o);
  EXPECT_GT(o["env_steps"].get<int64_t>(), 0);
  // The returned network is the one a run of exactly the selected step count ends with (selection
  // draws nothing from the training stream).
  IrlConfig shorter = c;
  shorter.online_selection.every = 0;
  shorter.method_tables["iq_learn"]["steps"] = o["selected_step"].get<int>();
  run_irl(data, "d.h5", shorter, out / "short");
  EXPECT_FALSE(
      json::parse(read_text_file(out / "short" / "result.json")).contains("online_selection"));
  RowMatrixF pa, pb;
  load_run_policy(out / "on")->action_scores(data.observations, pa);
  load_run_policy(out / "short")->action_scores(data.observations, pb);
  EXPECT_TRUE(pa == pb);
  // Each evaluation sees fresh start states: the returns are of episodes 2i and 2i + 1 from
  // reset(start_seed), so a different start seed gives a different record.
  IrlConfig moved = c;
  moved.online_selection.start_seed = 12345;
  run_irl(data, "d.h5", moved, out / "moved");
  EXPECT_EQ(
      json::parse(read_text_file(out / "moved" / "result.json"))["online_selection"]["start_seed"],
      12345);
  // end_seed bounds the selection's start states: 3 evaluations of 2 episodes need 6 seeds, so 5
  // stops the run at its third evaluation, naming the bound, and writes no run directory.
  IrlConfig bounded = c;
  bounded.online_selection.end_seed = bounded.online_selection.start_seed + 6;
  run_irl(data, "d.h5", bounded, out / "bounded");
  EXPECT_EQ(
      json::parse(read_text_file(out / "bounded" / "result.json"))["online_selection"]["end_seed"],
      800006);
  bounded.online_selection.end_seed = bounded.online_selection.start_seed + 5;
  EXPECT_EQ(error_from([&] { run_irl(data, "d.h5", bounded, out / "short-bound"); }),
            "online_selection: evaluation 3 would start episodes at reset(800004) to "
            "reset(800005), past end_seed = 800005: raise every or lower episodes");
  EXPECT_FALSE(fs::exists(out / "short-bound" / "result.json"));
  bounded.online_selection.end_seed = bounded.online_selection.start_seed + 1;  // < episodes
  EXPECT_NE(error_from([&] { run_irl(data, "d.h5", bounded, out / "tiny-bound"); })
                .find("end_seed: must be 0 (unbounded) or >= start_seed + episodes (800002), got "
                      "800001"),
            std::string::npos);

  // Refused: a method without it, data of no known env, and a negative interval.
  IrlConfig dsfn = c;
  dsfn.method = "tril+dsfn";
  EXPECT_NE(error_from([&] {
              run_irl(data, "d.h5", dsfn, out / "dsfn");
            }).find("online_selection.every: method tril+dsfn does not select online (avril, bc, "),
            std::string::npos);
  EXPECT_FALSE(fs::exists(out / "dsfn"));
  Dataset unknown = data;
  unknown.env_id = "NoSuchEnv-v0";
  EXPECT_EQ(error_from([&] { run_irl(unknown, "u.h5", c, out / "u"); }),
            "u.h5: online_selection needs the simulator of the dataset's env, and 'NoSuchEnv-v0' "
            "is not an environment batchirl has");
  EXPECT_FALSE(fs::exists(out / "u"));
  IrlConfig negative = c;
  negative.online_selection.every = -1;
  EXPECT_NE(error_from([&] {
              run_irl(data, "d.h5", negative, out / "neg");
            }).find("online_selection.every: must be >= 0"),
            std::string::npos);
  fs::remove_all(out);
}

// bc and tril select their π0 network online too, with fixed steps (selection replaces early
// stopping): the returned tril.h5 holds the best-rated checkpoint, equal to a fixed run of that
// many iterations; result.json records it as for the Q-network learners; validation stopping is
// refused before anything is written.
TEST(IrlPipelineTest, BcAndTrilSelectOnlineWithFixedSteps) {
  const Dataset data = demos(3);
  const fs::path out = absent_dir("online_selection_pi0");
  for (const std::string m : {"bc", "tril"}) {
    SCOPED_TRACE(m);
    IrlConfig c = small_config();
    c.method = m;
    c.tril.stopping = il::TrilStopping::kFixed;
    c.tril.max_iterations = 600;
    c.tril.eval_every = 100;
    c.online_selection.every = 200;
    c.online_selection.episodes = 2;
    run_irl(data, "d.h5", c, out / m);
    const json r = json::parse(read_text_file(out / m / "result.json"));
    ASSERT_TRUE(r.contains("online_selection")) << m;
    const json& o = r["online_selection"];
    expect_online_record(o);
    EXPECT_EQ(r[m]["best_iteration"], o["selected_step"]) << m;
    EXPECT_GT(o["env_steps"].get<int64_t>(), 0);
    // The same weights as a fixed run of the selected count, without selection.
    IrlConfig shorter = c;
    shorter.online_selection.every = 0;
    shorter.tril.max_iterations = o["selected_step"].get<int>();
    run_irl(data, "d.h5", shorter, out / (m + "-short"));
    EXPECT_FALSE(json::parse(read_text_file(out / (m + "-short") / "result.json"))
                     .contains("online_selection"));
    RowMatrixF pa, pb;
    load_run_policy(out / m)->probabilities(data.observations, pa);
    load_run_policy(out / (m + "-short"))->probabilities(data.observations, pb);
    EXPECT_TRUE(pa == pb) << m;
    // tril.h5 keeps the record, so a resumed run reports the same selection.
    EXPECT_EQ(il::load_tril(out / m / "tril.h5").history.selection.selected_step,
              o["selected_step"])
        << m;
    IrlConfig early = c;
    early.tril.stopping = il::TrilStopping::kValidation;
    EXPECT_EQ(error_from([&] { run_irl(data, "d.h5", early, out / (m + "-early")); }),
              fmt::format("online_selection.every: {} chooses its checkpoint online only with "
                          "tril.stopping = \"fixed\" (it replaces early stopping), got "
                          "\"validation\"",
                          m));
    EXPECT_FALSE(fs::exists(out / (m + "-early")));
  }
  fs::remove_all(out);
}

}  // namespace
}  // namespace batchirl
