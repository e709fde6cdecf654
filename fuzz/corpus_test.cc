// The fuzz corpora replayed in the ordinary suite: every seed and every committed finding
// (fuzz/corpus/<target>/) must end in success or a batchirl::Error, never anything else.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/targets.h"

namespace batchirl::fuzz {
namespace {

// fuzz/seeds.txt's files for t, then fuzz/corpus/<t>/.
std::vector<fs::path> corpus(const Target& t) {
  const fs::path repo(BATCHIRL_FUZZ_REPO);
  std::vector<fs::path> files;
  std::ifstream seeds(repo / "fuzz" / "seeds.txt");
  for (std::string name, path; seeds >> name;) {
    if (name.starts_with("#")) {
      std::getline(seeds, path);
      continue;
    }
    seeds >> path;
    if (name == t.name) files.push_back(repo / path);
  }
  const fs::path dir = repo / "fuzz" / "corpus" / std::string(t.name);
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file()) files.push_back(e.path());
  return files;
}

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(FuzzCorpus, EveryTargetHasSeedsAndEveryInputEndsCleanly) {
  ASSERT_EQ(targets().size(), 9u);
  for (const Target& t : targets()) {
    const std::vector<fs::path> files = corpus(t);
    EXPECT_FALSE(files.empty()) << t.name << ": no seed inputs";
    for (const fs::path& f : files) {
      ASSERT_TRUE(fs::exists(f)) << f;
      const std::string b = bytes_of(f);
      const auto* d = reinterpret_cast<const uint8_t*>(b.data());
      EXPECT_NO_THROW(t.run(d, b.size())) << t.name << ": " << f;
      // Truncations and a flipped byte: what a fuzzer tries first, and a reader must survive.
      for (size_t cut : {b.size() / 2, b.size() / 7, size_t{1}, size_t{0}})
        EXPECT_NO_THROW(t.run(d, cut)) << t.name << ": " << f << " cut at " << cut;
      std::string flipped = b;
      if (!flipped.empty()) flipped[flipped.size() / 3] ^= 0x5a;
      EXPECT_NO_THROW(t.run(reinterpret_cast<const uint8_t*>(flipped.data()), flipped.size()))
          << t.name << ": " << f << " with a flipped byte";
    }
  }
}

// The seeds that are valid files read successfully: the targets reach the real reader.
TEST(FuzzCorpus, ValidSeedsRead) {
  const fs::path repo(BATCHIRL_FUZZ_REPO);
  EXPECT_NO_THROW(read_d4rl(repo / "tests/data/datasets/d4rl_cartpole_v1_sample.hdf5"));
  EXPECT_NO_THROW(read_csv(repo / "fuzz/corpus/csv/two_episodes.csv"));
  EXPECT_NO_THROW(load_policy_file(repo / "models/experts/CartPole-v0/model.h5"));
  // The small seeds that fit libFuzzer's -max_len (the expert and the Minari sample do not).
  EXPECT_NO_THROW(load_policy_file(repo / "fuzz/corpus/model/bc_hidden8.h5"));
  EXPECT_NO_THROW(read_minari(repo / "fuzz/corpus/minari/two_episodes.hdf5"));
  EXPECT_NO_THROW(load_irl_config(repo / "experiments/irl-defaults.toml"));
  EXPECT_NO_THROW(load_experiment(repo / "experiments/smoke.toml"));
}

// A fuzzing finding (session 9): a D4RL file whose damaged object header made HDF5's openDataSet
// throw H5::FileIException past every handler (std::terminate in the fuzzer, "internal error" in
// the CLI, exit 3). It is now the one-line error naming the file and the dataset (exit 2).
TEST(FuzzCorpus, CorruptObjectHeaderIsAOneLineError) {
  const fs::path f = fs::path(BATCHIRL_FUZZ_REPO) / "fuzz/corpus/d4rl" /
                     "crash-ca03f55e5a0ccd202b9711d3ec7b939a1c8fddf1";
  try {
    read_d4rl(f);
    ADD_FAILURE() << "read";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(f.string() + ": ", 0), 0u) << what;
    EXPECT_NE(what.find("cannot open dataset 'next_observations'"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace batchirl::fuzz
