#include "batchirl/methods/run_reward.h"

#include <gtest/gtest.h>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/il/tril.h"
#include "batchirl/irl/basis_feature_map.h"
#include "batchirl/methods/test_util.h"

namespace batchirl {
namespace {
using namespace test_util;  // demos, small_config, baseline_config, fresh_dir, json_vector, fs,
                            // json

IrlConfig tiny(const std::string& method) {
  IrlConfig c = baseline_config(method);
  c.tril.max_iterations = 300;
  c.dsfn.max_iterations = 300;
  c.dqn.max_iterations = 300;
  c.al.max_iterations = 1;
  c.seed = 3;
  return c;
}

RowMatrixD phi_of(const FeatureMap& phi, const Dataset& data) {
  RowMatrixD out;
  phi.features(data.observations, data.actions, out);
  return out;
}

std::string error_of(const fs::path& run, const std::string& env = "") {
  try {
    load_run_reward(run, env);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RunReward, RebuildsEachMethodsPhiAndReadsW) {
  const Dataset data = demos(3);
  const fs::path base = fresh_dir("run_reward");

  // tril+dsfn: TRIL's φ of tril.h5 in the run's features mode.
  run_irl(data, "demos", tiny("tril+dsfn"), base / "tril_dsfn");
  const RunReward a = load_run_reward(base / "tril_dsfn", "CartPole-v0");
  const json wa = json::parse(read_text_file(base / "tril_dsfn" / "reward_weights.json"));
  EXPECT_EQ(a.method, "tril+dsfn");
  EXPECT_EQ(a.env_id, "CartPole-v0");
  EXPECT_EQ(a.phi->name(), wa["features"]);
  EXPECT_EQ(a.w, json_vector(wa["w"]));
  const il::TrilFeatures direct(il::load_tril(base / "tril_dsfn" / "tril.h5"),
                                il::TrilFeatureMode::kTrunkOnehot);
  EXPECT_EQ(phi_of(*a.phi, data), phi_of(direct, data));

  // lstd-mu on the basis: the env's recipe refitted from the run's seed.
  run_irl(data, "demos", tiny("lstd-mu"), base / "lstd");
  const RunReward b = load_run_reward(base / "lstd");
  EXPECT_EQ(b.method, "lstd-mu");
  EXPECT_EQ(b.phi->name(), "basis:fourier");
  EXPECT_EQ(b.w.size(), 200);
  const irl::BasisFeatureMap refit(irl::basis_recipe_for_env("CartPole-v0", 3));
  EXPECT_EQ(phi_of(*b.phi, data), phi_of(refit, data));
  const irl::BasisFeatureMap other_seed(irl::basis_recipe_for_env("CartPole-v0", 4));
  EXPECT_NE(phi_of(*b.phi, data), phi_of(other_seed, data));

  // Methods without a reward, and runs that are not there or are for another env.
  IrlConfig t = tiny("tril");
  run_irl(data, "demos", t, base / "tril");
  EXPECT_NE(error_of(base / "tril").find("method tril learns no reward"), std::string::npos)
      << error_of(base / "tril");
  EXPECT_NE(error_of(base / "missing").find("no such directory"), std::string::npos);
  EXPECT_NE(error_of(base / "tril_dsfn", "Acrobot-v1").find("not Acrobot-v1"), std::string::npos);
  // w must fit φ.
  write_text_atomically(base / "tril_dsfn" / "reward_weights.json",
                        json{{"features", wa["features"]}, {"w", {1.0, 2.0}}}.dump());
  EXPECT_NE(error_of(base / "tril_dsfn").find("w has 2 values"), std::string::npos)
      << error_of(base / "tril_dsfn");
  fs::remove_all(base);
}

}  // namespace
}  // namespace batchirl
