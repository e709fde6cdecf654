#include "batchirl/rl/dqn_checkpoint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/rl/dqn_test_util.h"

namespace batchirl::rl {
namespace {

using test_util::same_bits;
using test_util::temp_path;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

Transitions data(Eigen::Index n) {
  Transitions t;
  t.resize(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    t.obs.row(i) << static_cast<float>(i) * 0.1f, -0.2f;
    t.next_obs.row(i) << static_cast<float>(i) * 0.1f + 0.05f, 0.3f;
    t.actions[i] = static_cast<int>(i % 3);
    t.rewards[i] = static_cast<float>(i);
    t.terminated[i] = i % 4 == 0;
  }
  return t;
}

TEST(DqnCheckpoint, LearnerTransitionsAndSettingsRoundTrip) {
  QLearningSettings s;
  s.hidden = {8};
  s.batch_size = 4;
  const Transitions t = data(10);
  QLearner a(2, 3, s, 10, 50);
  a.replay().fill();
  for (int64_t i = 0; i < 20; ++i) a.update(t, i);
  nlohmann::json settings = settings_to_json(s);
  settings["target_return"] = std::numeric_limits<double>::quiet_NaN();  // written as null
  settings["max_steps"] = 7;
  const auto path = temp_path("ckpt_roundtrip.h5");
  write_dqn_checkpoint(path, "online", [&](DqnCheckpointWriter& w) {
    write_settings(w, settings, {"max_steps"});
    write_learner(w, a);
    write_transitions(w, t, 6);
    w.ints("rng", rng_words(Pcg64(3).state()));
  });

  QLearner b(2, 3, s, 10, 50);
  Transitions back;
  back.resize(10, 2);
  nlohmann::json longer = settings;
  longer["max_steps"] = 9;  // a key that may change
  read_dqn_checkpoint(path, "online", [&](DqnCheckpointReader& r) {
    check_settings(r, longer, {"max_steps"});
    read_learner(r, b);
    read_transitions(r, back, 6, 3);
    Pcg64 rng(0);
    rng.set_state(rng_from_words(r.ints("rng", 6)));
    EXPECT_EQ(rng.below(1000000), Pcg64(3).below(1000000));
  });
  EXPECT_TRUE(same_bits(a.online().params(), b.online().params()));
  EXPECT_TRUE(same_bits(a.target().params(), b.target().params()));
  EXPECT_TRUE(same_bits(a.adam().m(), b.adam().m()));
  EXPECT_EQ(b.adam().steps(), 20);
  EXPECT_EQ(back.obs.topRows(6), t.obs.topRows(6));
  EXPECT_EQ(back.next_obs.topRows(6), t.next_obs.topRows(6));
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(back.actions[i], t.actions[i]);
    EXPECT_EQ(back.rewards[i], t.rewards[i]);
    EXPECT_EQ(back.terminated[i], t.terminated[i]);
  }
  // Both learners continue alike: the replay state came back too.
  for (int64_t i = 20; i < 30; ++i) EXPECT_EQ(a.update(t, i), b.update(t, i));
  EXPECT_TRUE(same_bits(a.online().params(), b.online().params()));

  // Another setting, another mode, or another file: one-line Errors naming the file.
  nlohmann::json other = settings;
  other["lr"] = 1.0;
  const std::string e1 = error_of([&] {
    read_dqn_checkpoint(path, "online",
                        [&](DqnCheckpointReader& r) { check_settings(r, other, {"max_steps"}); });
  });
  EXPECT_NE(e1.find("different settings"), std::string::npos) << e1;
  const std::string e2 =
      error_of([&] { read_dqn_checkpoint(path, "offline", [](DqnCheckpointReader&) {}); });
  EXPECT_EQ(e2, path.string() + ": a online checkpoint, expected offline");
  const auto garbage = temp_path("ckpt_garbage.h5");
  write_text_atomically(garbage, "not hdf5");
  EXPECT_NE(error_of([&] {
              read_dqn_checkpoint(garbage, "online", [](DqnCheckpointReader&) {});
            }).find(garbage.string()),
            std::string::npos);
  std::filesystem::remove(path);
  std::filesystem::remove(garbage);
}

}  // namespace
}  // namespace batchirl::rl
