// The expert presets: the steps the committed experts (and reward transfer) train for.
#include "batchirl/rl/expert_preset.h"

#include <gtest/gtest.h>

namespace batchirl::rl {
namespace {

TEST(ExpertPreset, StepsPerEnvironment) {
  EXPECT_EQ(expert_preset("CartPole-v0").max_steps, 60000);
  EXPECT_EQ(expert_preset("CartPole-v1").max_steps, 150000);
  EXPECT_EQ(expert_preset("MountainCar-v0").max_steps, 250000);
  EXPECT_EQ(expert_preset("Acrobot-v1").max_steps, 150000);
  EXPECT_EQ(expert_preset("MountainCar-v0").train_every, 4);
  // Unknown ids: the defaults, checkpointing every 10000 steps like the presets.
  EXPECT_EQ(expert_preset("Other-v0").max_steps, OnlineDqnSettings{}.max_steps);
  EXPECT_EQ(expert_preset("Other-v0").checkpoint_every, 10000);
}

}  // namespace
}  // namespace batchirl::rl
