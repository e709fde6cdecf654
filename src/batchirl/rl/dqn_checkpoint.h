// Checkpoints of the Double DQN drivers (online_dqn.h, offline_dqn.h): one HDF5 file per run,
// replaced atomically, holding everything a run needs to continue bit-identically. This file has
// the parts both drivers write (format, mode, settings, the learner's networks, Adam and replay)
// and the typed datasets they add their own state with; uint64 words are stored bit for bit as
// int64.
#pragma once

#include <H5Cpp.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/core/types.h"
#include "batchirl/rl/q_learning.h"

namespace batchirl::rl {

class DqnCheckpointWriter {
 public:
  // Truncates path and writes the format tag and the driver's mode ("online" or "offline").
  DqnCheckpointWriter(const std::filesystem::path& path, const std::string& mode);
  void floats(const std::string& name, const float* data, std::vector<hsize_t> dims);
  void vecf(const std::string& name, const Eigen::VectorXf& v);
  void mat(const std::string& name, const RowMatrixF& m, Eigen::Index rows);  // the first rows
  void doubles(const std::string& name, const std::vector<double>& v);
  void ints(const std::string& name, const std::vector<int64_t>& v);
  void text(const std::string& name, const std::string& s);

 private:
  H5::H5File file_;
  H5::Group root_;
};

class DqnCheckpointReader {
 public:
  // Error unless path is a DQN checkpoint of this mode.
  DqnCheckpointReader(const std::filesystem::path& path, const std::string& mode);
  std::string text(const std::string& name);
  std::vector<float> floats(const std::string& name, std::vector<hsize_t> dims);
  void vecf(const std::string& name, Eigen::VectorXf& v, Eigen::Index n);
  void mat(const std::string& name, RowMatrixF& m, Eigen::Index rows);  // into the first rows
  std::vector<double> doubles(const std::string& name);
  std::vector<int64_t> ints(const std::string& name, std::size_t n);
  const std::string& where() const { return where_; }

 private:
  std::string where_;
  H5::H5File file_;
  H5::Group root_;
};

// Writes a checkpoint of `mode` to a temporary file through `body`, then renames it over path;
// HDF5 failures become an Error naming path.
void write_dqn_checkpoint(const std::filesystem::path& path, const std::string& mode,
                          const std::function<void(DqnCheckpointWriter&)>& body);
// Opens path as a checkpoint of `mode` for `body`; HDF5 failures become an Error naming path.
void read_dqn_checkpoint(const std::filesystem::path& path, const std::string& mode,
                         const std::function<void(DqnCheckpointReader&)>& body);

// A Pcg64 state as 6 words, and back.
std::vector<int64_t> rng_words(const Pcg64::State& s);
Pcg64::State rng_from_words(const std::vector<int64_t>& w);

// The learner's online and target weights, Adam state and replay state (priorities or size,
// ring position, RNG). Reading needs a learner built with the same dimensions and settings.
void write_learner(DqnCheckpointWriter& w, const QLearner& learner);
void read_learner(DqnCheckpointReader& r, QLearner& learner);

// The settings that must agree between a checkpoint and the run resuming it: all serialized
// settings but `may_change` (the run length and the checkpoint cadence). check_settings throws
// an Error showing both if they differ.
void write_settings(DqnCheckpointWriter& w, nlohmann::json settings,
                    std::initializer_list<const char*> may_change);
void check_settings(DqnCheckpointReader& r, nlohmann::json settings,
                    std::initializer_list<const char*> may_change);

// The first n transitions of a ring buffer (online replay), and back into a sized buffer.
void write_transitions(DqnCheckpointWriter& w, const Transitions& t, Eigen::Index n);
void read_transitions(DqnCheckpointReader& r, Transitions& t, Eigen::Index n, int num_actions);

}  // namespace batchirl::rl
