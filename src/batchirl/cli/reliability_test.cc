// Hostile inputs (issue 13): each test crafts a small bad file (or uses one under
// tests/data/hostile) and checks the one-line Error / exit code 2, or that nothing was damaged.
#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "batchirl/cli/cli_test_util.h"
#include "batchirl/core/atomic_file.h"
#include "batchirl/core/dir_lock.h"
#include "batchirl/core/error.h"
#include "batchirl/core/limits.h"
#include "batchirl/data/csv_io.h"
#include "batchirl/data/d4rl_io.h"
#include "batchirl/data/io.h"
#include "batchirl/data/minari_io.h"
#include "batchirl/data/test_util.h"
#include "batchirl/exp/irl_pipeline.h"
#include "batchirl/methods/method.h"
#include "batchirl/methods/run_settings.h"
#include "batchirl/methods/test_util.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/rl/dqn_settings.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test_util::run_cli;

const fs::path kRelRepo = test_util::repo_root();
const fs::path kHostile = fs::path(BATCHIRL_TEST_DATA) / "hostile";

fs::path fresh_rel(const std::string& name) {
  fs::path d = fs::temp_directory_path() / fmt::format("batchirl_rel_{}_{}", name, ::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The message of the Error f throws ("" if none; other exceptions fail the test).
using batchirl::testing::error_from;

std::string bytes_of(const fs::path& p) { return read_text_file(p); }

nn::Network<float> small_network(int hidden = 16) {
  nn::Architecture arch;
  arch.input_dim = 4;
  arch.parts = {nn::mlp_part("q", {hidden}, 2)};
  return nn::Network<float>(arch, uint64_t{1});
}

void save_with_metadata(const fs::path& path, const json& meta) {
  nn::ModelExtras extras;
  extras.metadata = meta.dump();
  nn::save_model(path, small_network(), extras);
}

// Replaces a root string attribute of an HDF5 file.
void set_root_string_attr(const fs::path& path, const std::string& name, const std::string& value) {
  H5::H5File f(path.string(), H5F_ACC_RDWR);
  if (f.attrExists(name)) f.removeAttr(name);
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  H5::Attribute a = f.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  a.write(type, value);
}

Dataset demos() { return test_util::lean_demos(2); }

// --- Crash ---------------------------------------------------------------------------------------

TEST(Hostile, BehaviourModelCyclesAreErrorsNotStackOverflows) {
  const fs::path dir = fresh_rel("cycle");
  save_with_metadata(dir / "self.h5",
                     {{"kind", "dqn"}, {"behavior", "self.h5"}, {"bcq_threshold", 0.3}});
  save_with_metadata(dir / "a.h5", {{"kind", "dqn"}, {"behavior", "b.h5"}, {"bcq_threshold", 0.3}});
  save_with_metadata(dir / "b.h5",
                     {{"kind", "dqn"}, {"behavior", "./a.h5"}, {"bcq_threshold", 0.3}});
  EXPECT_NE(error_from([&] { load_policy_file(dir / "self.h5"); }).find("already in its own chain"),
            std::string::npos);
  EXPECT_NE(error_from([&] { load_policy_file(dir / "a.h5"); }).find("already in its own chain"),
            std::string::npos);
  const auto r = run_cli(
      fmt::format("eval --env CartPole-v0 --model '{}' --episodes 1", (dir / "self.h5").string()),
      dir);
  EXPECT_EQ(r.code, 2) << r.output;
  fs::remove_all(dir);
}

// --- Damage --------------------------------------------------------------------------------------

TEST(Hostile, LateCheckedSettingsLeaveAFinishedRunUntouched) {
  const fs::path dir = fresh_rel("damage");
  save_dataset(dir / "d.h5", demos());
  const fs::path run = dir / "run";
  const auto first = run_cli(fmt::format("irl --data '{}' --method random --out '{}' --quiet",
                                         (dir / "d.h5").string(), run.string()),
                             dir);
  ASSERT_EQ(first.code, 0) << first.output;
  std::map<std::string, std::string> before;
  for (const auto& e : fs::recursive_directory_iterator(run))
    if (e.is_regular_file()) before[e.path().string()] = bytes_of(e.path());
  const std::vector<std::string> configs = {
      "[al]\nmax_iterations = -1\n",
      "[dsfn]\nhidden = [-64, 64]\n",
      "[dsfn]\ngamma = 2.0\n[dqn]\ngamma = 2.0\n[baseline.lstd]\ngamma = 2.0\n",
      "[dsfn]\nhidden = [70000, 70000]\neval_every = 0\n",
  };
  for (const std::string& text : configs) {
    write_text_atomically(dir / "bad.toml", text);
    const auto r =
        run_cli(fmt::format("irl --data '{}' --method random --out '{}' --config '{}'",
                            (dir / "d.h5").string(), run.string(), (dir / "bad.toml").string()),
                dir);
    EXPECT_EQ(r.code, 2) << text << r.output;
    EXPECT_NE(r.output.find("batchirl: error: "), std::string::npos) << r.output;
    std::map<std::string, std::string> after;
    for (const auto& e : fs::recursive_directory_iterator(run))
      if (e.is_regular_file()) after[e.path().string()] = bytes_of(e.path());
    EXPECT_TRUE(after == before) << "run directory changed for: " << text;
  }
  // A bad DSFN setting is refused before anything is written even for a method without DSFN.
  IrlConfig c;
  c.method = "random";
  c.dsfn.hidden = {0};
  c.quiet = true;
  const fs::path fresh_run = dir / "never";
  EXPECT_NE(error_from([&] { run_irl(demos(), "lean", c, fresh_run); }).find("dsfn.hidden"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(fresh_run));
  fs::remove_all(dir);
}

// A method that fails after it has written into its run directory (test only).
MethodResult run_fails_late(const MethodContext& ctx) {
  write_text_atomically(ctx.out_dir / "policies" / "half.txt", "half a run");
  write_text_atomically(ctx.out_dir / "result.json", "{}");
  fail("fails-late-test: failed after writing");
}
const bool kFailsLateRegistered = register_method({.name = "fails-late-test",
                                                   .summary = "test only: fails after writing",
                                                   .run = run_fails_late});

TEST(Hostile, AFailedRunOverAFinishedOneLeavesItWhole) {
  ASSERT_TRUE(kFailsLateRegistered);
  const fs::path dir = fresh_rel("replace");
  const fs::path run = dir / "run";
  IrlConfig c;
  c.method = "random";
  c.quiet = true;
  const Dataset data = demos();
  run_irl(data, "lean", c, run);
  std::map<std::string, std::string> before;
  for (const auto& e : fs::recursive_directory_iterator(run))
    if (e.is_regular_file()) before[e.path().string()] = bytes_of(e.path());
  IrlConfig late = c;
  late.method = "fails-late-test";
  EXPECT_NE(error_from([&] { run_irl(data, "lean", late, run); }).find("failed after writing"),
            std::string::npos);
  std::map<std::string, std::string> after;
  for (const auto& e : fs::recursive_directory_iterator(run))
    if (e.is_regular_file()) after[e.path().string()] = bytes_of(e.path());
  EXPECT_TRUE(after == before) << "the finished run was touched by the failed one";
  // Nothing is left beside it, and a successful rerun replaces it as a whole.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  write_text_atomically(run / "stale.txt", "from before");
  c.seed = 5;
  run_irl(data, "lean", c, run);
  EXPECT_FALSE(fs::exists(run / "stale.txt"));
  EXPECT_EQ(json::parse(read_text_file(run / "result.json"))["seed"], 5);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

// --- Locks ---------------------------------------------------------------------------------------

TEST(Hostile, ASecondProcessOnOneOutDirectoryIsRefused) {
  const fs::path dir = fresh_rel("lock");
  save_dataset(dir / "d.h5", demos());
  const fs::path run = dir / "run";
  {
    const DirLock held(run, "irl --out");
    EXPECT_EQ(read_text_file(run / DirLock::kFileName), fmt::format("{}\n", ::getpid()));
    // Another holder, even in this process, is refused (flock is per open file).
    EXPECT_NE(error_from([&] {
                DirLock again(run, "irl --out");
              }).find("locked by another batchirl process"),
              std::string::npos);
    const auto r = run_cli(fmt::format("irl --data '{}' --method random --out '{}' --quiet",
                                       (dir / "d.h5").string(), run.string()),
                           dir);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(fmt::format("irl --out: locked by another batchirl process (pid {})",
                                        ::getpid())),
              std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(run / "result.json"));
    // The grid command takes the same lock on its --out (run from the repository, where the
    // smoke grid's experts are).
    const int status = std::system(
        fmt::format(
            "cd '{}' && '{}' experiment experiments/smoke.toml --out '{}' --quiet > '{}' 2>&1",
            kRelRepo.string(), BATCHIRL_CLI, run.string(), (dir / "grid.txt").string())
            .c_str());
    const std::string g = read_text_file(dir / "grid.txt");
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << g;
    EXPECT_NE(g.find("experiment --out: locked by another batchirl process"), std::string::npos)
        << g;
  }
  EXPECT_FALSE(fs::exists(run / DirLock::kFileName));  // released and removed
  // A stale lock (its owner killed: the file stays, the flock went with the process) is taken
  // over, and the run succeeds.
  write_text_atomically(run / DirLock::kFileName, "999999999\n");
  const auto r = run_cli(fmt::format("irl --data '{}' --method random --out '{}' --quiet",
                                     (dir / "d.h5").string(), run.string()),
                         dir);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(run / "result.json"));
  EXPECT_FALSE(fs::exists(run / DirLock::kFileName));
  fs::remove_all(dir);
}

// --- Exit 3 where the input is at fault; hangs; resource limits ----------------------------------

TEST(Hostile, HugeDeclaredDatasetSizesAreErrorsBeforeAllocating) {
  const fs::path dir = fresh_rel("huge");
  // observations declared (1e9, 4) float32 but never written: 16 GB of fill values.
  {
    H5::H5File f((dir / "huge.h5").string(), H5F_ACC_TRUNC);
    hsize_t dims[2] = {1000000000, 4};
    f.createDataSet("observations", H5::PredType::IEEE_F32LE, H5::DataSpace(2, dims));
  }
  const std::string e = error_from([&] { load_dataset(dir / "huge.h5"); });
  EXPECT_NE(e.find("observations"), std::string::npos) << e;
  EXPECT_NE(e.find("over the cap"), std::string::npos) << e;
  // Within the caps but stored in no bytes: (1e6, 64).
  {
    H5::H5File f((dir / "hollow.h5").string(), H5F_ACC_TRUNC);
    hsize_t dims[2] = {1000000, 64};
    f.createDataSet("observations", H5::PredType::IEEE_F32LE, H5::DataSpace(2, dims));
  }
  EXPECT_NE(error_from([&] { load_dataset(dir / "hollow.h5"); }).find("the file stores only"),
            std::string::npos);
  const auto r = run_cli(fmt::format("data info '{}'", (dir / "huge.h5").string()), dir);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(Hostile, DeclaredActionCountsAreCapped) {
  const fs::path dir = fresh_rel("actions");
  const Dataset d = demos();
  for (const int64_t n : {int64_t{2000000000}, int64_t{-5}}) {
    write_d4rl(dir / "d.h5", d);
    {
      H5::H5File f((dir / "d.h5").string(), H5F_ACC_RDWR);
      H5::Group meta = f.openGroup("metadata");
      meta.unlink("num_actions");
      H5::DataSet s =
          meta.createDataSet("num_actions", H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR));
      s.write(&n, H5::PredType::NATIVE_INT64);
    }
    const std::string e = error_from([&] { load_dataset(dir / "d.h5"); });
    EXPECT_NE(e.find("metadata/num_actions"), std::string::npos) << e;
    // A CSV header's num_actions alike.
    std::string csv = to_csv(d);
    const std::size_t at = csv.find("num_actions=");
    ASSERT_NE(at, std::string::npos);
    csv.replace(at, csv.find('\n', at) - at, fmt::format("num_actions={}", n));
    write_text_atomically(dir / "d.csv", csv);
    EXPECT_NE(error_from([&] { load_dataset(dir / "d.csv"); }).find("num_actions"),
              std::string::npos);
  }
  // No metadata, one label 1e6: not 1 000 001 actions.
  std::string csv = to_csv(d);
  csv.erase(csv.find("# num_actions="),
            csv.find('\n', csv.find("# num_actions=")) + 1 - csv.find("# num_actions="));
  write_text_atomically(dir / "plain.csv", csv);
  const Dataset plain = load_dataset(dir / "plain.csv");
  ASSERT_EQ(plain.num_actions, 2);
  Dataset big = plain;
  big.actions[0] = 1000000;
  big.num_actions = 1000001;
  std::string bad = to_csv(big);
  bad.erase(bad.find("# num_actions="),
            bad.find('\n', bad.find("# num_actions=")) + 1 - bad.find("# num_actions="));
  write_text_atomically(dir / "label.csv", bad);
  const std::string e = error_from([&] { load_dataset(dir / "label.csv"); });
  EXPECT_NE(e.find(fmt::format("over the cap of {} actions", limits::kMaxActions)),
            std::string::npos)
      << e;
  fs::remove_all(dir);
}

TEST(Hostile, HugeArchitecturesAreErrorsBeforeAllocating) {
  const fs::path dir = fresh_rel("arch");
  nn::save_model(dir / "m.h5", small_network());
  json arch = nn::to_json(small_network().architecture());
  // 70000 x 70000: ~20 GB of weights; and a huge output layer.
  arch["parts"][0]["layers"][0]["out"] = 70000;
  auto& layers = arch["parts"][0]["layers"];
  const json first = layers[0];
  layers.insert(layers.begin() + 1, first);  // 70000 -> 70000 -> 2
  set_root_string_attr(dir / "m.h5", "architecture", arch.dump());
  const auto t0 = std::chrono::steady_clock::now();
  std::string e = error_from([&] { nn::load_model<float>(dir / "m.h5"); });
  EXPECT_NE(e.find("parameters"), std::string::npos) << e;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  arch = nn::to_json(small_network().architecture());
  arch["parts"][0]["layers"][1]["out"] = 2000000000;
  set_root_string_attr(dir / "m.h5", "architecture", arch.dump());
  e = error_from([&] { nn::load_model<float>(dir / "m.h5"); });
  EXPECT_NE(e.find(fmt::format("over the cap of {}", limits::kMaxLayerWidth)), std::string::npos)
      << e;
  const auto r = run_cli(
      fmt::format("eval --env CartPole-v0 --model '{}' --episodes 1", (dir / "m.h5").string()),
      dir);
  EXPECT_EQ(r.code, 2) << r.output;
  fs::remove_all(dir);
}

TEST(Hostile, ModelScalarTypeMustBeFloat32OrFloat64) {
  const fs::path dir = fresh_rel("scalar");
  // scalar = "float128" is not a model batchirl wrote.
  nn::save_model(dir / "s.h5", small_network());
  set_root_string_attr(dir / "s.h5", "scalar", "float128");
  EXPECT_NE(error_from([&] { nn::load_model<float>(dir / "s.h5"); }).find("scalar"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(Hostile, TypeWrongResultJsonNamesTheFile) {
  const fs::path dir = fresh_rel("result");
  const fs::path run = dir / "run";
  IrlConfig c;
  c.method = "random";
  c.quiet = true;
  // A real data file, so that eval reads the episode lists too.
  const Dataset data = demos();
  save_dataset(dir / "d.h5", data);
  run_irl(data, (dir / "d.h5").string(), c, run);
  const json good = json::parse(read_text_file(run / "result.json"));
  const std::string where = (run / "result.json").string();
  {
    json bad = good;
    bad["final_policy"]["kind"] = 5;
    write_text_atomically(run / "result.json", bad.dump());
    const std::string e = error_from([&] { load_run_policy(run); });
    EXPECT_NE(e.find(where + ": final_policy.kind"), std::string::npos) << e;
  }
  for (const auto& [pointer, value] :
       std::vector<std::pair<std::string, json>>{{"/final_policy/kind", 5},
                                                 {"/data", 5},
                                                 {"/test_episodes", "x"},
                                                 {"/validation_episodes", {"a"}}}) {
    json bad = good;
    bad[json::json_pointer(pointer)] = value;
    write_text_atomically(run / "result.json", bad.dump());
    const auto r =
        run_cli(fmt::format("eval --env CartPole-v0 --run '{}' --episodes 1", run.string()), dir);
    EXPECT_EQ(r.code, 2) << pointer << r.output;
    EXPECT_NE(r.output.find("batchirl: error: " + where), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("[json.exception"), std::string::npos) << r.output;
  }
  fs::remove_all(dir);
}

// --- Accepted silently ---------------------------------------------------------------------------

TEST(Hostile, OutOfRangeSeedsAndSettingsAreRefused) {
  const fs::path dir = fresh_rel("seeds");
  for (const char* seed : {"-1", "18446744073709551616", "1.5", "x"}) {
    const auto r = run_cli(fmt::format("irl --data nowhere.h5 --method random --out '{}' --seed {}",
                                       (dir / "out").string(), seed),
                           dir);
    EXPECT_EQ(r.code, 2) << seed << r.output;
    EXPECT_NE(r.output.find("batchirl: error: command line: --seed"), std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
  const auto ok = run_cli("env verify --env CartPole-v0 --help", dir);
  EXPECT_EQ(ok.code, 0);
  auto toml_error = [&](const std::string& text) {
    write_text_atomically(dir / "c.toml", text);
    return error_from([&] { load_irl_config(dir / "c.toml"); });
  };
  EXPECT_NE(toml_error("seed = -1\n").find("seed: must be >= 0"), std::string::npos);
  EXPECT_NE(toml_error("[dsfn]\nbatch_size = 64.5\n").find("dsfn.batch_size"), std::string::npos);
  EXPECT_NE(toml_error("[tril]\nhidden = [200000]\n").find("tril.hidden"), std::string::npos);
  write_text_atomically(dir / "dqn.toml", "buffer_capacity = 4000000000000\n");
  EXPECT_NE(error_from([&] {
              rl::load_online_dqn_settings_toml(dir / "dqn.toml", {});
            }).find("buffer_capacity: 4000000000000 is over the cap"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(Hostile, MinariCountsMustBeIntegersWithinTheirCaps) {
  const fs::path dir = fresh_rel("minari");
  write_minari(dir / "m", demos());
  const fs::path meta_path = minari_data_dir(dir / "m") / "metadata.json";
  const json meta = json::parse(read_text_file(meta_path));
  for (const json& steps : {json(1e30), json(-3), json(uint64_t{1} << 62)}) {
    json bad = meta;
    bad["total_steps"] = steps;
    write_text_atomically(meta_path, bad.dump());
    const std::string e = error_from([&] { load_dataset(dir / "m"); });
    EXPECT_NE(e.find("total_steps"), std::string::npos) << steps << ": " << e;
  }
  fs::remove_all(dir);
}

TEST(Hostile, CsvObservationColumnsMustNotHaveGaps) {
  const fs::path dir = fresh_rel("gap");
  std::string csv = to_csv(demos());
  // obs_0, obs_1, obs_2, obs_3 → obs_0, obs_5, obs_2, obs_3: obs_1 missing.
  csv.replace(csv.find(",obs_1,"), 7, ",obs_5,");
  write_text_atomically(dir / "gap.csv", csv);
  const std::string e = error_from([&] { load_dataset(dir / "gap.csv"); });
  EXPECT_NE(e.find("but no obs_1 (numbered columns must run 0, 1, 2"), std::string::npos) << e;
  fs::remove_all(dir);
}

// --- Wrong class of error ------------------------------------------------------------------------

TEST(Hostile, ReferenceCsvWithNanIsMalformedNotAMismatch) {
  const fs::path dir = fresh_rel("verify");
  const auto r = run_cli(
      fmt::format("env verify --env CartPole-v1 '{}'", (kHostile / "verify_nan.csv").string()),
      dir);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("line 3: column 'next_state_2': 'nan' is not a finite number"),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

TEST(Hostile, CommandLineErrorsAreOneLine) {
  const fs::path dir = fresh_rel("cli");
  for (const std::string args : {"irl", "eval --env CartPole-v0 --model m.h5 --episodes 0",
                                 "eval --env CartPole-v0 --model m.h5 --gamma 2", "frobnicate"}) {
    const auto r = run_cli(args, dir);
    EXPECT_EQ(r.code, 2) << args << r.output;
    EXPECT_EQ(r.output.rfind("batchirl: error: command line: ", 0), 0u) << args << r.output;
    EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << args << r.output;
    EXPECT_EQ(r.output.find("1797"), std::string::npos) << r.output;
  }
  fs::remove_all(dir);
}

// --- Silent corruption ---------------------------------------------------------------------------

// Flips one byte in the middle of the first occurrence of `needle` in the file.
void flip_inside(const fs::path& path, const std::string& needle) {
  std::string bytes = bytes_of(path);
  const std::size_t at = bytes.find(needle);
  ASSERT_NE(at, std::string::npos);
  bytes[at + needle.size() / 2] ^= 0x5a;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(Hostile, FlippedBytesInModelsAndDatasetsAreDetected) {
  const fs::path dir = fresh_rel("flip");
  const nn::Network<float> net = small_network(64);
  nn::save_model(dir / "m.h5", net);
  ASSERT_NO_THROW(nn::load_model<float>(dir / "m.h5"));
  auto w = net.weight(0, 0);
  flip_inside(dir / "m.h5", std::string(reinterpret_cast<const char*>(w.data()),
                                        static_cast<std::size_t>(w.size()) * sizeof(float)));
  const std::string e = error_from([&] { nn::load_model<float>(dir / "m.h5"); });
  EXPECT_NE(e.find("parts/q/layers/0/W"), std::string::npos) << e;

  // A Minari file (uncompressed, so the observations' bytes are in the file as they are).
  const Dataset d = demos();
  write_minari(dir / "m", d);
  ASSERT_NO_THROW(load_dataset(dir / "m"));
  flip_inside(
      minari_data_dir(dir / "m") / "main_data.hdf5",
      std::string(reinterpret_cast<const char*>(d.observations.data()), 40 * sizeof(float)));
  const std::string de = error_from([&] { load_dataset(dir / "m"); });
  EXPECT_NE(de.find("observations"), std::string::npos) << de;
  fs::remove_all(dir);
}

// --- Reproducible bytes --------------------------------------------------------------------------

TEST(Hostile, RewrittenFilesAreByteIdentical) {
  const fs::path dir = fresh_rel("bytes");
  const nn::Network<float> net = small_network();
  const Dataset d = demos();
  nn::save_model(dir / "a.h5", net);
  save_dataset(dir / "a_data.h5", d);
  write_minari(dir / "a_minari", d);
  // HDF5 stamps object headers in seconds: a second apart, tracked times would differ.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  nn::save_model(dir / "b.h5", net);
  save_dataset(dir / "b_data.h5", d);
  write_minari(dir / "b_minari", d);
  EXPECT_TRUE(bytes_of(dir / "a.h5") == bytes_of(dir / "b.h5"));
  EXPECT_TRUE(bytes_of(dir / "a_data.h5") == bytes_of(dir / "b_data.h5"));
  EXPECT_TRUE(bytes_of(minari_data_dir(dir / "a_minari") / "main_data.hdf5") ==
              bytes_of(minari_data_dir(dir / "b_minari") / "main_data.hdf5"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace batchirl
