#include "batchirl/exp/irl_pipeline.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/io.h"
#include "batchirl/data/split.h"
#include "batchirl/eval/action_match.h"
#include "batchirl/eval/collect.h"
#include "batchirl/rl/test_policies.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

using LeanPolicy = test_util::LeanCartPolePolicy;

Dataset demos(int episodes) {
  auto env = make_env("CartPole-v0");
  RolloutSettings s;
  s.episodes = episodes;
  s.seed = 7;
  return collect_episodes(*env, LeanPolicy(), s);
}

// Small iteration counts keep the test fast; the code path is the full one.
IrlConfig small_config() {
  IrlConfig c;
  c.quiet = true;
  c.tril.max_iterations = 1500;
  c.dsfn.max_iterations = 1000;
  c.dqn.max_iterations = 1000;
  c.al.max_iterations = 2;
  c.al.margin_tolerance = 0.0;  // force the IRL iterations to run
  return c;
}

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("batchirl_irl_" + name);
  fs::remove_all(d);
  return d;
}

TEST(IrlPipelineTest, TrilDsfnWritesAReloadableRunDirectory) {
  Dataset data = demos(4);
  fs::path out = fresh_dir("full");
  IrlRunSummary s = run_irl(data, "lean-4", small_config(), out);
  EXPECT_EQ(s.method, "tril+dsfn");
  EXPECT_EQ(s.iterations, 2);
  EXPECT_EQ(s.stop_reason, "max_iterations");
  for (const char* f : {"config.toml", "result.json", "history.csv", "reward_weights.json",
                        "tril.h5", "policies/pi_1.h5", "policies/pi_2.h5", "log.txt"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  json result = json::parse(read_text_file(out / "result.json"));
  ASSERT_EQ(result["history"].size(), 3u);
  json w = json::parse(read_text_file(out / "reward_weights.json"));
  EXPECT_EQ(w["w"].size(), static_cast<std::size_t>(64 + 2));  // trunk_onehot φ
  EXPECT_NEAR(
      Eigen::Map<const Eigen::VectorXd>(w["w"].get<std::vector<double>>().data(), 66).norm(), 1.0,
      1e-9);
  // The run directory reloads and re-evaluates to the same numbers.
  auto policy = load_run_policy(out);
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1), s.validation_top1);
  EXPECT_DOUBLE_EQ(result["validation_top1"].get<double>(), s.validation_top1);
  // The config as run parses back to the same settings.
  IrlConfig again = load_irl_config(out / "config.toml");
  EXPECT_EQ(to_json(again).dump(), to_json(load_irl_config(out / "config.toml")).dump());
  EXPECT_EQ(again.al.max_iterations, 2);
  EXPECT_EQ(again.dqn.max_iterations, 1000);
  fs::remove_all(out);
}

TEST(IrlPipelineTest, SameSeedSameRunAndTrilAloneIsPiZero) {
  Dataset data = demos(3);
  IrlConfig c = small_config();
  c.method = IrlMethod::kTril;
  fs::path a = fresh_dir("a"), b = fresh_dir("b");
  IrlRunSummary ra = run_irl(data, "x", c, a);
  IrlRunSummary rb = run_irl(data, "x", c, b);
  EXPECT_EQ(ra.validation_top1, rb.validation_top1);
  json ja = json::parse(read_text_file(a / "result.json"));
  EXPECT_EQ(ja["final_policy"]["path"], "tril.h5");
  EXPECT_FALSE(fs::exists(a / "history.csv"));
  // BC is TRIL with no transition head.
  c.method = IrlMethod::kBc;
  run_irl(data, "x", c, b);
  il::TrilModel bc = il::load_tril(b / "tril.h5");
  EXPECT_FALSE(bc.has_transition_head());
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(IrlPipelineTest, BadConfigurationsGetClearErrors) {
  EXPECT_THROW(parse_irl_method("gail"), Error);
  fs::path dir = fresh_dir("bad");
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
  EXPECT_NE(config_error("seed = [1\n").find("c.toml: line"), std::string::npos);
  // An empty dataset, and continuous actions.
  Dataset empty = demos(1).empty_like();
  EXPECT_THROW(run_irl(empty, "empty", small_config(), dir / "run"), Error);
  fs::remove_all(dir);
}

TEST(IrlPipelineTest, CliRunsAndRejectsBadInput) {
  fs::path dir = fresh_dir("cli");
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

// The baselines: a smaller TRIL/BC (π0) and at most two IRL iterations keep these fast.
IrlConfig baseline_config(IrlMethod m) {
  IrlConfig c = small_config();
  c.method = m;
  c.tril.max_iterations = 500;
  return c;
}

Eigen::VectorXd json_vector(const json& j) {
  std::vector<double> v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

TEST(IrlPipelineTest, LstdMuRunsTheLoopOnTheHandMadeBasisWithoutAnEnvironment) {
  Dataset data = demos(4);
  ASSERT_EQ(data.env_id, "CartPole-v0");
  fs::path out = fresh_dir("lstd");
  const int64_t envs = Env::instances_created();
  IrlRunSummary s = run_irl(data, "lean-4", baseline_config(IrlMethod::kLstdMu), out);
  EXPECT_EQ(Env::instances_created(), envs);  // batch only: the basis needs only the env's box
  EXPECT_EQ(s.method, "lstd-mu");
  EXPECT_EQ(s.iterations, 2);
  for (const char* f : {"config.toml", "result.json", "history.csv", "reward_weights.json",
                        "tril.h5", "policies/pi_1.h5", "policies/pi_2.h5", "log.txt"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  // π0 is behaviour cloning by default (baseline.pi0 = "bc").
  EXPECT_FALSE(il::load_tril(out / "tril.h5").has_transition_head());
  json result = json::parse(read_text_file(out / "result.json"));
  EXPECT_EQ(result["features"], "basis:fourier");
  ASSERT_EQ(result["lstd_fits"].size(), 3u);  // π0, π1, π2
  EXPECT_EQ(result["lstd_fits"][0]["dim_psi"], 200);
  json w = json::parse(read_text_file(out / "reward_weights.json"));
  EXPECT_EQ(w["w"].size(), 200u);  // 100 random Fourier features x 2 actions
  EXPECT_NEAR(json_vector(w["w"]).norm(), 1.0, 1e-9);
  // (1−γ)μ_E and every (1−γ)μ_j are recorded; the margin is the distance of μ_E to their hull.
  EXPECT_EQ(result["mu_expert"].size(), 200u);
  auto policy = load_run_policy(out);
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1), s.validation_top1);
  IrlConfig again = load_irl_config(out / "config.toml");
  EXPECT_EQ(again.method, IrlMethod::kLstdMu);
  EXPECT_EQ(again.baseline.features, "basis");
  EXPECT_DOUBLE_EQ(again.baseline.lstd.ridge, 0.01);
  fs::remove_all(out);
}

TEST(IrlPipelineTest, ScirlRecordsClassifierAndMdpSolverPolicies) {
  Dataset data = demos(4);
  fs::path out = fresh_dir("scirl");
  IrlRunSummary s = run_irl(data, "lean-4", baseline_config(IrlMethod::kScirl), out);
  EXPECT_EQ(s.method, "scirl");
  for (const char* f : {"config.toml", "result.json", "reward_weights.json", "tril.h5",
                        "policies/scirl_classifier.json", "policies/scirl_dqn.h5", "log.txt"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  json result = json::parse(read_text_file(out / "result.json"));
  EXPECT_EQ(result["final_policy"]["path"], "policies/scirl_classifier.json");
  const json& pols = result["policies"];
  EXPECT_DOUBLE_EQ(pols["classifier"]["validation_top1"].get<double>(), s.validation_top1);
  EXPECT_GT(pols["mdp_solver"]["dqn_iterations"].get<int64_t>(), 0);
  EXPECT_LT(result["scirl"]["objective"].get<double>(),
            result["scirl"]["objective_at_zero"].get<double>());
  // Both policies reload and give the recorded numbers.
  Split split = split_episodes(data, {0.7, 0});
  auto classifier = load_run_policy(out);
  EXPECT_EQ(classifier->name(), "scirl");
  EXPECT_DOUBLE_EQ(top_k_match(*classifier, split.validation, 1), s.validation_top1);
  auto dqn = load_policy_file(out / "policies/scirl_dqn.h5");
  EXPECT_DOUBLE_EQ(top_k_match(*dqn, split.validation, 1),
                   pols["mdp_solver"]["validation_top1"].get<double>());
  // The reward handed to the DQN is the classifier's w, unit-normed.
  json w = json::parse(read_text_file(out / "reward_weights.json"));
  const Eigen::VectorXd wc = json_vector(w["w_classifier"]);
  EXPECT_LT((json_vector(w["w"]) - wc / wc.norm()).cwiseAbs().maxCoeff(), 1e-12);
  // A corrupted basis record is caught on load rather than silently giving another policy.
  json file = json::parse(read_text_file(out / "policies/scirl_classifier.json"));
  file["features"]["basis"]["offsets"][0] = 0.123;
  write_text_atomically(out / "policies/bad.json", file.dump());
  EXPECT_THROW(load_policy_file(out / "policies/bad.json"), Error);
  fs::remove_all(out);
}

TEST(IrlPipelineTest, BaselinesWarmStartedWithTrilFeatures) {
  Dataset data = demos(3);
  fs::path out = fresh_dir("scirl_tril");
  IrlConfig c = baseline_config(IrlMethod::kScirl);
  c.baseline.features = "tril";  // π0 stays BC, so TRIL is trained beside it for φ
  IrlRunSummary s = run_irl(data, "lean-3", c, out);
  EXPECT_TRUE(fs::exists(out / "tril_features.h5"));
  EXPECT_TRUE(il::load_tril(out / "tril_features.h5").has_transition_head());
  json result = json::parse(read_text_file(out / "result.json"));
  EXPECT_EQ(result["features"], "tril:trunk_onehot");
  auto policy = load_run_policy(out);
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1), s.validation_top1);
  // A dataset whose env has no hand-made basis works with TRIL's φ, and fails with the basis.
  data.env_id = "Sepsis";
  c.method = IrlMethod::kLstdMu;
  c.al.max_iterations = 1;
  c.baseline.pi0 = "tril";  // one model for π0 and φ
  EXPECT_NO_THROW(run_irl(data, "sepsis-like", c, out / "lstd"));
  EXPECT_FALSE(fs::exists(out / "lstd" / "tril_features.h5"));
  c.baseline.features = "basis";
  try {
    run_irl(data, "sepsis-like", c, out / "unknown");
    ADD_FAILURE() << "no error for an env without a basis";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Sepsis"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out / "unknown" / "tril.h5"));  // failed before any training
  fs::remove_all(out);
}

TEST(IrlPipelineTest, RandomBaselineTrainsNothing) {
  Dataset data = demos(3);
  fs::path out = fresh_dir("random");
  IrlRunSummary s = run_irl(data, "lean-3", baseline_config(IrlMethod::kRandom), out);
  EXPECT_FALSE(fs::exists(out / "tril.h5"));
  EXPECT_TRUE(fs::exists(out / "result.json"));
  auto policy = load_run_policy(out);
  EXPECT_EQ(policy->name(), "random");
  Split split = split_episodes(data, {0.7, 0});
  EXPECT_DOUBLE_EQ(top_k_match(*policy, split.validation, 1), s.validation_top1);
  fs::remove_all(out);
}

TEST(IrlPipelineTest, BadBaselineConfigurationsGetClearErrors) {
  fs::path dir = fresh_dir("bad_baseline");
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
  EXPECT_EQ(parse_irl_method("lstd-mu"), IrlMethod::kLstdMu);
  EXPECT_EQ(parse_irl_method("random"), IrlMethod::kRandom);
  fs::remove_all(dir);
}

TEST(IrlPipelineTest, CliEvaluatesBaselineRunDirectories) {
  fs::path dir = fresh_dir("cli_baselines");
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

TEST(IrlPipelineResumeTest, ResumedRunEqualsUninterruptedOne) {
  namespace fs = std::filesystem;
  using nlohmann::json;
  Dataset data = collect_episodes(*make_env("CartPole-v0"), test_util::LeanCartPolePolicy(),
                                  RolloutSettings{3, 7, false, true});
  IrlConfig c;
  c.quiet = true;
  c.tril.max_iterations = 800;
  c.dsfn.max_iterations = 600;
  c.dqn.max_iterations = 400;
  c.al.max_iterations = 2;
  c.al.margin_tolerance = 0.0;
  const fs::path a = fs::temp_directory_path() / "batchirl_resume_a";
  const fs::path b = fs::temp_directory_path() / "batchirl_resume_b";
  fs::remove_all(a);
  fs::remove_all(b);
  run_irl(data, "x", c, a);
  // A run killed during its second IRL iteration: π_2 and its record are missing, no result yet.
  fs::copy(a, b, fs::copy_options::recursive);
  fs::remove(b / "result.json");
  fs::remove(b / "policies" / "pi_2.h5");
  json progress = json::parse(read_text_file(b / "progress.json"));
  progress["dqn_iterations"].erase("2");
  progress["mu"].erase("2");
  write_text_atomically(b / "progress.json", progress.dump());
  run_irl(data, "x", c, b, /*resume=*/true);
  json ra = json::parse(read_text_file(a / "result.json"));
  json rb = json::parse(read_text_file(b / "result.json"));
  EXPECT_EQ(ra["history"], rb["history"]);
  EXPECT_EQ(ra["validation_top1"], rb["validation_top1"]);
  EXPECT_EQ(ra["final_policy"], rb["final_policy"]);
  EXPECT_NE(read_text_file(b / "log.txt").find("reused from an earlier run"), std::string::npos);
  // A different configuration cannot resume that directory.
  c.dqn.max_iterations = 500;
  EXPECT_THROW(run_irl(data, "x", c, b, true), Error);
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
}  // namespace batchirl
