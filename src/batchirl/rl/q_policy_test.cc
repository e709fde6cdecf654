#include "batchirl/rl/q_policy.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/rl/dqn_test_util.h"

namespace batchirl::rl {
namespace {

using test_util::same_bits;
using test_util::temp_path;

TEST(QPolicy, SavedModelLoadsBitIdentically) {
  auto spec = env_spec("MountainCar-v0");
  nn::Network<float> net(q_architecture(2, 3, {8, 8}), 7);
  QPolicy p(net, box_normalizer(spec));
  const auto path = temp_path("q.h5");
  p.save(path, "{\"note\": 1}");
  auto q = QPolicy::load(path);
  EXPECT_TRUE(same_bits(p.network().params(), q->network().params()));
  ASSERT_TRUE(q->normalizer().has_value());
  EXPECT_EQ(q->normalizer()->mean, p.normalizer()->mean);
  EXPECT_EQ(q->normalizer()->std, p.normalizer()->std);
  RowMatrixF obs(2, 2), a, b;
  obs << -0.5f, 0.01f, 0.3f, -0.06f;
  p.action_scores(obs, a);
  q->action_scores(obs, b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(q->num_actions(), 3);
  std::filesystem::remove(path);
}

TEST(QPolicy, BadModelFilesGiveErrors) {
  EXPECT_THROW(QPolicy::load(temp_path("missing.h5")), Error);
  const auto garbage = temp_path("garbage.h5");
  write_text_atomically(garbage, "not hdf5");
  EXPECT_THROW(QPolicy::load(garbage), Error);
  // A valid model file that is not a Q-network (two parts).
  nn::Architecture arch = q_architecture(2, 3, {4});
  arch.parts.push_back(nn::mlp_part("extra", {4}, 2));
  const auto two = temp_path("two.h5");
  nn::save_model(two, nn::Network<float>(arch, 1));
  try {
    QPolicy::load(two);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a Q-network"), std::string::npos) << e.what();
  }
  std::filesystem::remove(garbage);
  std::filesystem::remove(two);
}

}  // namespace
}  // namespace batchirl::rl
