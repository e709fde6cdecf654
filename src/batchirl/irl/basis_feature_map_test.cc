#include "batchirl/irl/basis_feature_map.h"

#include <gtest/gtest.h>

#include <string>

#include "batchirl/core/error.h"

namespace batchirl::irl {
namespace {

TEST(BasisFeatureMap, ThesisBasisPerEnvironment) {
  struct Case {
    const char* id;
    const char* kind;
    int dim;
  };
  for (const Case& c : {Case{"MountainCar-v0", "gaussian", 75}, Case{"CartPole-v0", "fourier", 200},
                        Case{"Acrobot-v1", "fourier", 300}}) {
    BasisFeatureMap m(basis_recipe_for_env(c.id, 3));
    EXPECT_EQ(m.recipe().kind, c.kind) << c.id;
    EXPECT_EQ(m.dim(), c.dim) << c.id;
    EXPECT_EQ(m.name(), std::string("basis:") + c.kind);
  }
  try {
    basis_recipe_for_env("Pendulum-v1", 0);
    ADD_FAILURE() << "no error for an env without a basis";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Pendulum-v1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(basis_recipe_for_env("", 0), Error);
}

TEST(BasisFeatureMap, BatchedFeaturesAreTheBasisRowsAndSurviveJson) {
  BasisFeatureMap m(basis_recipe_for_env("CartPole-v0", 7));
  RowMatrixF obs(3, 4);
  obs << 0.01f, -0.2f, 0.03f, 0.5f,  //
      -1.0f, 0.4f, -0.1f, -0.3f,     //
      2.0f, 1.5f, 0.2f, 2.5f;
  std::vector<int32_t> actions = {1, 0, 1};
  RowMatrixD f;
  m.features(obs, actions, f);
  ASSERT_EQ(f.rows(), 3);
  ASSERT_EQ(f.cols(), 200);
  for (int i = 0; i < 3; ++i) {
    const Eigen::VectorXd want = m.basis().features(std::span<const float>(obs.row(i).data(), 4),
                                                    actions[static_cast<std::size_t>(i)]);
    EXPECT_EQ(f.row(i).transpose(), want);
  }
  // CartPole's velocities are unbounded: the box holds ±inf, stored as strings.
  const nlohmann::json j = m.to_json();
  EXPECT_EQ(j["obs_high"][1], "inf");
  BasisFeatureMap back = BasisFeatureMap::from_json(nlohmann::json::parse(j.dump()), "test");
  RowMatrixD g;
  back.features(obs, actions, g);
  EXPECT_EQ(f, g);
  // A record that does not match its recipe, or misses a field, is an error.
  nlohmann::json bad = j;
  bad["weights"][0][0] = 1.5;
  EXPECT_THROW(BasisFeatureMap::from_json(bad, "test"), Error);
  bad = j;
  bad["settings"]["seed"] = 8;
  EXPECT_THROW(BasisFeatureMap::from_json(bad, "test"), Error);
  bad = j;
  bad.erase("offsets");
  EXPECT_THROW(BasisFeatureMap::from_json(bad, "test"), Error);
  bad = j;
  bad["kind"] = "wavelet";
  EXPECT_THROW(BasisFeatureMap::from_json(bad, "test"), Error);
  // Bad rows.
  std::vector<int32_t> bad_actions = {0, 2, 1};
  EXPECT_THROW(m.features(obs, bad_actions, f), Error);
  EXPECT_THROW(m.features(RowMatrixF::Zero(3, 2), actions, f), Error);
  std::vector<int32_t> short_actions = {0};
  EXPECT_THROW(m.features(obs, short_actions, f), Error);
}

TEST(BasisFeatureMap, GaussianRecordRoundTrips) {
  BasisFeatureMap m(basis_recipe_for_env("MountainCar-v0", 1));
  BasisFeatureMap back = BasisFeatureMap::from_json(m.to_json(), "test");
  EXPECT_EQ(back.basis().centres(), m.basis().centres());
  EXPECT_EQ(back.basis().sigma(), m.basis().sigma());
  nlohmann::json bad = m.to_json();
  bad["sigma"] = 2.0 * m.basis().sigma();
  EXPECT_THROW(BasisFeatureMap::from_json(bad, "test"), Error);
}

}  // namespace
}  // namespace batchirl::irl
