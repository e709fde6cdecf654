#include "batchirl/env/reference_replay.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"

namespace batchirl {
namespace {

const std::string kDir = std::string(BATCHIRL_TEST_DATA) + "/gymnasium/";

struct RefFile {
  const char* env_id;
  const char* file;
  int64_t rows;
};

// Every row of every reference file, bit for bit (row counts from shared/reference's notes; the
// edge files counted from the files themselves).
TEST(ReferenceReplayTest, EveryRowOfEveryReferenceFileMatches) {
  const RefFile files[] = {
      {"CartPole-v0", "CartPole-v0.csv", 380},
      {"CartPole-v1", "CartPole-v1.csv", 339},
      {"CartPole-v1", "CartPole_edge.csv", 42},
      {"MountainCar-v0", "MountainCar-v0.csv", 8447},
      {"MountainCar-v0", "MountainCar_edge.csv", 242},
      {"Acrobot-v1", "Acrobot-v1.csv", 9954},
      {"Acrobot-v1", "Acrobot_edge.csv", 35},
  };
  for (const auto& f : files) {
    SCOPED_TRACE(f.file);
    const ReplayReport r = replay_reference_csv(f.env_id, kDir + f.file);
    EXPECT_EQ(r.rows_checked, f.rows);
    EXPECT_EQ(r.mismatches, 0);
    for (const auto& m : r.first_mismatches) ADD_FAILURE() << m;
  }
}

class ReplayBadFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("batchirl_replay_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const auto path = dir_ / name;
    write_text_atomically(path, text);
    return path.string();
  }
  // The message of the Error that replaying text as env_id throws ("" if none).
  std::string error_of(const std::string& env_id, const std::string& text) {
    const std::string path = write("bad.csv", text);
    try {
      replay_reference_csv(env_id, path);
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      return e.what();
    }
    return "";
  }

  std::filesystem::path dir_;
};

const std::string kMcHeader =
    "episode,t,state_0,state_1,action,reward,terminated,next_state_0,next_state_1,truncated\n";
const std::string kMcRow = "0,0,-0.5,0.0,2,-1.0,0,-0.49,0.001,0\n";

TEST_F(ReplayBadFileTest, TamperedValueIsAMismatchNotAnError) {
  // One real MountainCar row with next_state_1 changed in its last digit.
  const std::string path = write(
      "tampered.csv",
      kMcHeader +
          "0,0,-0.5126969126159912,0.0,2,-1.0,0,-0.5117786620125903,0.0009182506034009008,0\n");
  const ReplayReport r = replay_reference_csv("MountainCar-v0", path);
  EXPECT_EQ(r.rows_checked, 1);
  EXPECT_EQ(r.mismatches, 1);
  ASSERT_EQ(r.first_mismatches.size(), 1u);
  EXPECT_NE(r.first_mismatches[0].find("line 2"), std::string::npos) << r.first_mismatches[0];
  EXPECT_NE(r.first_mismatches[0].find("next_state_1"), std::string::npos);
}

TEST_F(ReplayBadFileTest, EmptyFile) {
  EXPECT_NE(error_of("MountainCar-v0", "").find("empty file"), std::string::npos);
  EXPECT_NE(error_of("MountainCar-v0", "\n\n").find("empty file"), std::string::npos);
}

TEST_F(ReplayBadFileTest, HeaderOnly) {
  EXPECT_NE(error_of("MountainCar-v0", kMcHeader).find("no data rows"), std::string::npos);
}

TEST_F(ReplayBadFileTest, MissingColumn) {
  const std::string msg =
      error_of("MountainCar-v0",
               "episode,t,state_0,state_1,action,terminated,next_state_0,next_state_1,truncated\n"
               "0,0,-0.5,0.0,2,0,-0.49,0.001,0\n");
  EXPECT_NE(msg.find("line 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing column 'reward'"), std::string::npos) << msg;
}

TEST_F(ReplayBadFileTest, WrongStateWidthForEnv) {
  // A CartPole file (4 state values) replayed as MountainCar (2).
  const std::string msg = error_of("MountainCar-v0", read_text_file(kDir + "CartPole-v0.csv"));
  EXPECT_NE(msg.find("line 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'state_*'"), std::string::npos) << msg;
  // A MountainCar file replayed as CartPole lacks state_2.
  const std::string msg2 = error_of("CartPole-v1", kMcHeader + kMcRow);
  EXPECT_NE(msg2.find("missing column 'state_2'"), std::string::npos) << msg2;
}

TEST_F(ReplayBadFileTest, WrongObsWidth) {
  const std::string msg =
      error_of("MountainCar-v0",
               "t,state_0,state_1,action,reward,terminated,next_state_0,next_state_1,"
               "truncated,obs_0\n0,-0.5,0.0,2,-1.0,0,-0.49,0.001,0,-0.5\n");
  EXPECT_NE(msg.find("missing column 'obs_1'"), std::string::npos) << msg;
}

TEST_F(ReplayBadFileTest, WrongNumberOfFields) {
  const std::string msg =
      error_of("MountainCar-v0", kMcHeader + kMcRow + kMcRow + "0,2,-0.5,0.0,2,-1.0,0,-0.49,0\n");
  EXPECT_NE(msg.find("line 4: 9 fields, the header has 10"), std::string::npos) << msg;
}

TEST_F(ReplayBadFileTest, NonNumber) {
  const std::string msg =
      error_of("MountainCar-v0", kMcHeader + kMcRow + "0,1,-0.5,abc,2,-1.0,0,-0.49,0.001,0\n");
  EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'state_1': 'abc' is not a number"), std::string::npos) << msg;
  const std::string msg2 =
      error_of("MountainCar-v0", kMcHeader + "0,0,-0.5,0.0,2,-1.0,0,-0.49x,0.001,0\n");
  EXPECT_NE(msg2.find("line 2: column 'next_state_0'"), std::string::npos) << msg2;
  const std::string msg3 =
      error_of("MountainCar-v0", kMcHeader + "0,0,-0.5,,2,-1.0,0,-0.49,0.001,0\n");
  EXPECT_NE(msg3.find("line 2: column 'state_1'"), std::string::npos) << msg3;
}

TEST_F(ReplayBadFileTest, BadBooleanAndAction) {
  const std::string msg =
      error_of("MountainCar-v0", kMcHeader + "0,0,-0.5,0.0,2,-1.0,2,-0.49,0.001,0\n");
  EXPECT_NE(msg.find("line 2: column 'terminated': '2' is not 0 or 1"), std::string::npos) << msg;
  const std::string msg2 =
      error_of("MountainCar-v0", kMcHeader + "0,0,-0.5,0.0,3,-1.0,0,-0.49,0.001,0\n");
  EXPECT_NE(msg2.find("line 2: column 'action': 3 is out of range [0, 3) for MountainCar-v0"),
            std::string::npos)
      << msg2;
}

TEST_F(ReplayBadFileTest, MissingFile) {
  EXPECT_THROW(replay_reference_csv("CartPole-v1", (dir_ / "nope.csv").string()), Error);
}

}  // namespace
}  // namespace batchirl
