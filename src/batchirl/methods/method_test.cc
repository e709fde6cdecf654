#include "batchirl/methods/method.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/rl/trpo_policy.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// A method defined in this file only, registered like every real one: proves that a method with
// its own settings table, its own final-policy record and its own JSON policy files needs no
// edit anywhere else (the pipeline, config files and policy loading read the registry).
struct ConstantSettings {
  int action = 0;
  double confidence = 1.0;
};
void validate(const ConstantSettings& s) {
  require(s.action >= 0, "action: must be >= 0, got {}", s.action);
  require(s.confidence > 0 && s.confidence <= 1, "confidence: must be in (0, 1], got {}",
          s.confidence);
}
BATCHIRL_SETTINGS(ConstantSettings, action, confidence)

// Always the same action (with probability `confidence`; the rest spread uniformly).
class ConstantPolicy : public Policy {
 public:
  ConstantPolicy(int obs_dim, int num_actions, int action, double confidence)
      : obs_dim_(obs_dim), num_actions_(num_actions), action_(action), confidence_(confidence) {}
  int num_actions() const override { return num_actions_; }
  int obs_dim() const override { return obs_dim_; }
  void probabilities(const RowMatrixF& obs, RowMatrixF& probs) const override {
    const float rest =
        num_actions_ > 1 ? static_cast<float>((1 - confidence_) / (num_actions_ - 1)) : 0;
    probs.setConstant(obs.rows(), num_actions_, rest);
    probs.col(action_).setConstant(static_cast<float>(confidence_));
  }
  std::string name() const override { return "constant"; }

 private:
  int obs_dim_, num_actions_, action_;
  double confidence_;
};

MethodResult run_constant(const MethodContext& ctx) {
  const ConstantSettings s = settings_from_json<ConstantSettings>(ctx.own_table(), "constant");
  require(s.action < ctx.data.num_actions, "constant.action: {} is not an action of the data",
          s.action);
  write_text_atomically(ctx.out_dir / "policies/constant.json",
                        json{{"kind", "constant_test"},
                             {"obs_dim", ctx.data.obs_dim()},
                             {"num_actions", ctx.data.num_actions},
                             {"action", s.action},
                             {"confidence", s.confidence}}
                            .dump());
  MethodResult r;
  r.final_policy = std::make_shared<ConstantPolicy>(ctx.data.obs_dim(), ctx.data.num_actions,
                                                    s.action, s.confidence);
  r.final_policy_record = {{"kind", "constant_record"}, {"file", "policies/constant.json"}};
  r.extra["constant_action"] = s.action;
  return r;
}

std::shared_ptr<const Policy> load_constant_file(const json& j, const fs::path&) {
  return std::make_shared<ConstantPolicy>(j.at("obs_dim").get<int>(),
                                          j.at("num_actions").get<int>(), j.at("action").get<int>(),
                                          j.at("confidence").get<double>());
}

const bool registered = register_method({
    .name = "constant-test",
    .summary = "test only: a constant action",
    .settings = method_settings<ConstantSettings>("constant"),
    .run = run_constant,
    .policy_records = {{"constant_record",
                        [](const json& rec, const fs::path& dir, const std::string&) {
                          return load_policy_file(dir / rec.at("file").get<std::string>());
                        }}},
    .policy_files = {{"constant_test", load_constant_file}},
});

TEST(MethodRegistry, HoldsTheThesisMethodsAndNamesThemInErrors) {
  for (const char* m : {"bc", "tril", "tril+dsfn", "lstd-mu", "scirl", "random"})
    EXPECT_EQ(find_method(m).name, m);
  try {
    find_method("gail");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown method 'gail'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("tril+dsfn"), std::string::npos) << e.what();
  }
  EXPECT_THROW(register_method({.name = "bc", .run = run_constant}), Error);  // taken
  EXPECT_THROW(register_method({.name = "no-run"}), Error);
}

TEST(MethodRegistry, AMethodDefinedElsewhereRunsWithItsOwnTableAndPolicies) {
  const fs::path dir = test_util::fresh_dir("registry");
  fs::create_directories(dir);
  // Its table binds like every settings table: defaults, unknown keys, validate.
  write_text_atomically(dir / "c.toml",
                        "method = \"constant-test\"\nquiet = true\n[constant]\naction = 1\n");
  IrlConfig c = load_irl_config(dir / "c.toml");
  EXPECT_EQ(c.method_tables["constant"]["action"], 1);
  EXPECT_EQ(c.method_tables["constant"]["confidence"], 1.0);
  auto error_of = [&](const std::string& text) -> std::string {
    write_text_atomically(dir / "bad.toml", text);
    try {
      load_irl_config(dir / "bad.toml");
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("[constant]\nactoin = 1\n").find("constant: unknown key 'actoin'"),
            std::string::npos);
  EXPECT_NE(error_of("[constant]\nconfidence = 2.0\n").find("confidence: must be in (0, 1]"),
            std::string::npos);
  EXPECT_NE(error_of("[constnt]\naction = 1\n").find("unknown key 'constnt'"), std::string::npos);

  const Dataset data = test_util::lean_demos(2);
  const fs::path run = dir / "run";
  IrlRunSummary s = run_irl(data, "lean-2", c, run);
  EXPECT_EQ(s.method, "constant-test");
  // config.toml records the method's table; result.json its extras; the policy reloads.
  EXPECT_EQ(load_irl_config(run / "config.toml").method_tables["constant"]["action"], 1);
  json result = json::parse(read_text_file(run / "result.json"));
  EXPECT_EQ(result["constant_action"], 1);
  auto policy = load_run_policy(run);
  EXPECT_EQ(policy->name(), "constant");
  RowMatrixF probs;
  policy->probabilities(data.observations.topRows(3), probs);
  EXPECT_EQ(probs(0, 1), 1.0f);
  // Unknown JSON policy kinds are errors naming the file.
  write_text_atomically(dir / "x.json", R"({"kind": "mystery"})");
  EXPECT_THROW(load_policy_file(dir / "x.json"), Error);
  fs::remove_all(dir);
}

// A TRPO policy file (kind "trpo") loads through the one entry point eval and demos use, as
// the distribution it was saved with, and with the same probabilities.
TEST(MethodRegistryTest, LoadPolicyFileReadsTrpoPolicies) {
  const fs::path dir =
      fs::temp_directory_path() / ("batchirl_trpo_file_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  rl::TrpoPolicyModel cat(ActionSpace::discrete(3), 2, {4}, 0.0, 3);
  rl::save_trpo_policy(dir / "cat.h5", cat, std::nullopt);
  auto policy = load_policy_file(dir / "cat.h5");
  EXPECT_EQ(policy->name(), "categorical");
  RowMatrixF obs(2, 2), pa, pb;
  obs << 0.1f, -2.0f, 3.0f, 0.5f;
  policy->probabilities(obs, pa);
  cat.policy(std::nullopt)->probabilities(obs, pb);
  EXPECT_EQ(pa, pb);
  rl::TrpoPolicyModel gauss(ActionSpace::box(2, -1, 1), 2, {4}, -0.5, 3);
  rl::save_trpo_policy(dir / "g.h5", gauss, std::nullopt);
  EXPECT_EQ(load_policy_file(dir / "g.h5")->name(), "gaussian");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
