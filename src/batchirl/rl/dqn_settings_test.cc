#include "batchirl/rl/dqn_settings.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/core/toml_json.h"
#include "batchirl/rl/dqn_test_util.h"

namespace batchirl::rl {
namespace {

using test_util::temp_path;

std::set<std::string> keys(const nlohmann::json& j) {
  std::set<std::string> k;
  for (const auto& [key, value] : j.items()) k.insert(key);
  return k;
}

template <typename T>
std::string error_of(const nlohmann::json& j) {
  try {
    settings_from_json<T>(j, "run.toml: dqn");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(DqnSettings, EachDriverHasItsOwnKeysAndSharesTheRest) {
  const std::set<std::string> shared = keys(settings_to_json(QLearningSettings{}));
  EXPECT_EQ(shared, (std::set<std::string>{"adam_eps", "batch_size", "gamma", "grad_clip_norm",
                                           "hidden", "huber_delta", "lr", "per_alpha", "per_beta0",
                                           "per_eps", "prioritized", "seed", "tau"}));
  std::set<std::string> online = keys(settings_to_json(OnlineDqnSettings{}));
  std::set<std::string> offline = keys(settings_to_json(OfflineDqnSettings{}));
  for (const std::string& k : shared) {
    EXPECT_EQ(online.erase(k), 1u) << k;
    EXPECT_EQ(offline.erase(k), 1u) << k;
  }
  EXPECT_EQ(online,
            (std::set<std::string>{"buffer_capacity", "checkpoint_every", "confirm_episodes",
                                   "eps_end", "eps_fraction", "eps_start", "eval_episodes",
                                   "eval_every", "gradient_steps", "learning_starts", "max_steps",
                                   "normalize_observations", "target_return", "train_every"}));
  EXPECT_EQ(offline, (std::set<std::string>{"bcq_threshold", "checkpoint_every", "max_iterations",
                                            "offline_normalize", "val_check_every",
                                            "val_loss_target", "val_max_transitions"}));
}

TEST(DqnSettings, OneDriversKeyIsAnErrorInTheOthersTable) {
  EXPECT_EQ(error_of<OfflineDqnSettings>({{"eps_start", 0.5}}),
            "run.toml: dqn: unknown key 'eps_start'");
  EXPECT_EQ(error_of<OfflineDqnSettings>({{"confirm_episodes", 10}}),
            "run.toml: dqn: unknown key 'confirm_episodes'");
  EXPECT_EQ(error_of<OnlineDqnSettings>({{"max_iterations", 10}}),
            "run.toml: dqn: unknown key 'max_iterations'");
  // Fields that are set per run are never keys.
  EXPECT_EQ(error_of<OnlineDqnSettings>({{"quiet", true}}), "run.toml: dqn: unknown key 'quiet'");
  EXPECT_EQ(error_of<OfflineDqnSettings>({{"checkpoint_path", "x"}}),
            "run.toml: dqn: unknown key 'checkpoint_path'");
}

TEST(DqnSettings, ValuesAreCheckedWithThePath) {
  EXPECT_EQ(error_of<OfflineDqnSettings>({{"lr", "x"}}), "run.toml: dqn.lr: wrong type (\"x\")");
  EXPECT_EQ(error_of<OnlineDqnSettings>({{"max_steps", 1.5}}),
            "run.toml: dqn.max_steps: wrong type (1.5), expected an integer");
  EXPECT_EQ(error_of<OfflineDqnSettings>({{"gamma", 2.0}}),
            "run.toml: dqn.gamma: must be in [0, 1], got 2");
  EXPECT_EQ(error_of<OfflineDqnSettings>({{"bcq_threshold", -1}}),
            "run.toml: dqn.bcq_threshold: must be in [0, 1], got -1");
  EXPECT_EQ(error_of<OnlineDqnSettings>({{"eps_fraction", 3}}),
            "run.toml: dqn.eps_fraction: must be in [0, 1]");
  EXPECT_NE(error_of<OnlineDqnSettings>({{"hidden", nlohmann::json::array()}}).find("hidden"),
            std::string::npos);
  EXPECT_NE(error_of<OnlineDqnSettings>({{"batch_size", -3}}).find("batch_size"),
            std::string::npos);
}

TEST(DqnSettings, OnlineTomlRoundTripOverABase) {
  OnlineDqnSettings s;
  s.hidden = {64, 32};
  s.lr = 1e-3;
  s.prioritized = false;
  s.seed = 42;
  s.eps_fraction = 0.2;
  s.target_return = -110.0;
  const auto path = temp_path("s.toml");
  write_text_atomically(path, json_to_toml(settings_to_json(s)));
  const OnlineDqnSettings t = load_online_dqn_settings_toml(path);
  EXPECT_EQ(settings_to_json(t), settings_to_json(s));
  // A file of a few keys over a base keeps the base's other values.
  write_text_atomically(path, "lr = 2e-3\n");
  const OnlineDqnSettings u = load_online_dqn_settings_toml(path, s);
  EXPECT_EQ(u.lr, 2e-3);
  EXPECT_EQ(u.hidden, s.hidden);
  EXPECT_EQ(u.target_return, -110.0);
  // NaN (the env's threshold) survives JSON, which writes it as null.
  const nlohmann::json j = nlohmann::json::parse(settings_to_json(OnlineDqnSettings{}).dump());
  EXPECT_TRUE(j["target_return"].is_null());
  EXPECT_TRUE(std::isnan(settings_from_json<OnlineDqnSettings>(j, "x").target_return));
  write_text_atomically(path, "lr = 1e-3\nlearning_rate = 2\n");
  try {
    load_online_dqn_settings_toml(path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": unknown key 'learning_rate'");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace batchirl::rl
