#include "batchirl/rl/dqn_checkpoint.h"

#include <algorithm>
#include <bit>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"
#include "batchirl/data/h5_util.h"

namespace batchirl::rl {

namespace {
constexpr const char* kCheckpointFormat = "batchirl-dqn-checkpoint";
}  // namespace

DqnCheckpointWriter::DqnCheckpointWriter(const std::filesystem::path& path, const std::string& mode)
    : file_(h5::create_file(path)), root_(file_.openGroup("/")) {
  text("format", kCheckpointFormat);
  text("mode", mode);
}

void DqnCheckpointWriter::floats(const std::string& name, const float* data,
                                 std::vector<hsize_t> dims) {
  h5::write_floats(root_, name, data, dims, {});
}

void DqnCheckpointWriter::vecf(const std::string& name, const Eigen::VectorXf& v) {
  floats(name, v.data(), {static_cast<hsize_t>(v.size())});
}

void DqnCheckpointWriter::mat(const std::string& name, const RowMatrixF& m, Eigen::Index rows) {
  floats(name, m.data(), {static_cast<hsize_t>(rows), static_cast<hsize_t>(m.cols())});
}

void DqnCheckpointWriter::doubles(const std::string& name, const std::vector<double>& v) {
  h5::write_doubles(root_, name, v.data(), {static_cast<hsize_t>(v.size())}, {});
}

void DqnCheckpointWriter::ints(const std::string& name, const std::vector<int64_t>& v) {
  h5::write_int64s(root_, name, v.data(), {static_cast<hsize_t>(v.size())}, {});
}

void DqnCheckpointWriter::text(const std::string& name, const std::string& s) {
  h5::write_string(root_, name, s);
}

DqnCheckpointReader::DqnCheckpointReader(const std::filesystem::path& path, const std::string& mode)
    : where_(path.string()), file_(h5::open_for_reading(path)), root_(file_.openGroup("/")) {
  const std::string format = text("format");
  require(format == kCheckpointFormat, "{}: not a DQN checkpoint (format '{}')", where_, format);
  const std::string m = text("mode");
  require(m == mode, "{}: a {} checkpoint, expected {}", where_, m, mode);
}

std::string DqnCheckpointReader::text(const std::string& name) {
  return h5::read_string(root_, name, where_);
}

std::vector<float> DqnCheckpointReader::floats(const std::string& name, std::vector<hsize_t> dims) {
  h5::Array<float> a = h5::read_numeric<float>(root_, name, where_);
  require(a.dims == dims, "{}: {}: unexpected shape", where_, name);
  return std::move(a.values);
}

void DqnCheckpointReader::vecf(const std::string& name, Eigen::VectorXf& v, Eigen::Index n) {
  std::vector<float> x = floats(name, {static_cast<hsize_t>(n)});
  v = Eigen::Map<Eigen::VectorXf>(x.data(), n);
}

void DqnCheckpointReader::mat(const std::string& name, RowMatrixF& m, Eigen::Index rows) {
  std::vector<float> x = floats(name, {static_cast<hsize_t>(rows), static_cast<hsize_t>(m.cols())});
  std::copy(x.begin(), x.end(), m.data());
}

std::vector<double> DqnCheckpointReader::doubles(const std::string& name) {
  h5::Array<double> a = h5::read_numeric<double>(root_, name, where_);
  require(a.dims.size() == 1, "{}: {}: expected a vector", where_, name);
  return std::move(a.values);
}

std::vector<int64_t> DqnCheckpointReader::ints(const std::string& name, std::size_t n) {
  h5::Array<int64_t> a = h5::read_numeric<int64_t>(root_, name, where_);
  require(a.dims.size() == 1 && a.values.size() == n, "{}: {}: expected {} integers", where_, name,
          n);
  return std::move(a.values);
}

void write_dqn_checkpoint(const std::filesystem::path& path, const std::string& mode,
                          const std::function<void(DqnCheckpointWriter&)>& body) {
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    try {
      DqnCheckpointWriter w(tmp, mode);
      body(w);
    } catch (const H5::Exception& e) {
      fail("{}: cannot write checkpoint: {}", path.string(), e.getDetailMsg());
    }
  });
}

void read_dqn_checkpoint(const std::filesystem::path& path, const std::string& mode,
                         const std::function<void(DqnCheckpointReader&)>& body) {
  h5::quiet();
  try {
    DqnCheckpointReader r(path, mode);
    body(r);
  } catch (const H5::Exception& e) {
    fail("{}: cannot read checkpoint: {}", path.string(), e.getDetailMsg());
  }
}

std::vector<int64_t> rng_words(const Pcg64::State& s) {
  return {std::bit_cast<int64_t>(s.state_hi), std::bit_cast<int64_t>(s.state_lo),
          std::bit_cast<int64_t>(s.inc_hi),   std::bit_cast<int64_t>(s.inc_lo),
          s.has_spare_normal ? 1 : 0,         std::bit_cast<int64_t>(s.spare_normal)};
}

Pcg64::State rng_from_words(const std::vector<int64_t>& w) {
  return Pcg64::State{std::bit_cast<uint64_t>(w[0]),
                      std::bit_cast<uint64_t>(w[1]),
                      std::bit_cast<uint64_t>(w[2]),
                      std::bit_cast<uint64_t>(w[3]),
                      w[4] != 0,
                      std::bit_cast<double>(w[5])};
}

namespace {

// Replay state: slot ring position, priorities and RNG (uniform: size instead of priorities).
void write_replay(DqnCheckpointWriter& w, const Replay& replay) {
  if (const auto* per = dynamic_cast<const PrioritizedReplay*>(&replay)) {
    PrioritizedReplay::State st = per->state();
    w.doubles("replay_priorities", st.priorities);
    w.doubles("replay_max_priority", {st.max_priority});
    w.ints("replay_next", {static_cast<int64_t>(st.next)});
    w.ints("replay_rng", rng_words(st.rng));
  } else {
    const auto& uni = dynamic_cast<const UniformReplay&>(replay);
    UniformReplay::State st = uni.state();
    w.ints("replay_size", {static_cast<int64_t>(st.size)});
    w.ints("replay_next", {static_cast<int64_t>(st.next)});
    w.ints("replay_rng", rng_words(st.rng));
  }
}

void read_replay(DqnCheckpointReader& r, Replay& replay) {
  if (auto* per = dynamic_cast<PrioritizedReplay*>(&replay)) {
    PrioritizedReplay::State st;
    st.priorities = r.doubles("replay_priorities");
    const std::vector<double> mp = r.doubles("replay_max_priority");
    require(mp.size() == 1, "{}: replay_max_priority: expected one value", r.where());
    st.max_priority = mp[0];
    st.next = static_cast<std::size_t>(r.ints("replay_next", 1)[0]);
    st.rng = rng_from_words(r.ints("replay_rng", 6));
    per->set_state(st);
  } else {
    auto& uni = dynamic_cast<UniformReplay&>(replay);
    UniformReplay::State st;
    st.size = static_cast<std::size_t>(r.ints("replay_size", 1)[0]);
    st.next = static_cast<std::size_t>(r.ints("replay_next", 1)[0]);
    st.rng = rng_from_words(r.ints("replay_rng", 6));
    uni.set_state(st);
  }
}

nlohmann::json without(nlohmann::json settings, std::initializer_list<const char*> keys) {
  for (const char* k : keys) settings.erase(k);
  return settings;
}

}  // namespace

void write_learner(DqnCheckpointWriter& w, const QLearner& learner) {
  w.vecf("online", learner.online().params());
  w.vecf("target", learner.target().params());
  w.vecf("adam_m", learner.adam().m());
  w.vecf("adam_v", learner.adam().v());
  w.ints("adam_t", {learner.adam().steps()});
  write_replay(w, learner.replay());
}

void read_learner(DqnCheckpointReader& r, QLearner& learner) {
  const Eigen::Index n = learner.online().num_params();
  r.vecf("online", learner.online().params(), n);
  r.vecf("target", learner.target().params(), n);
  Eigen::VectorXf m, v;
  r.vecf("adam_m", m, n);
  r.vecf("adam_v", v, n);
  learner.adam().restore(m, v, r.ints("adam_t", 1)[0]);
  read_replay(r, learner.replay());
}

void write_settings(DqnCheckpointWriter& w, nlohmann::json settings,
                    std::initializer_list<const char*> may_change) {
  w.text("settings", without(std::move(settings), may_change).dump());
}

void check_settings(DqnCheckpointReader& r, nlohmann::json settings,
                    std::initializer_list<const char*> may_change) {
  const nlohmann::json saved = nlohmann::json::parse(r.text("settings"));
  // Through text as written, so that NaN (stored as null) compares equal to itself.
  const nlohmann::json now = nlohmann::json::parse(without(std::move(settings), may_change).dump());
  require(saved == now, "{}: checkpoint was written with different settings ({} vs {})", r.where(),
          saved.dump(), now.dump());
}

void write_transitions(DqnCheckpointWriter& w, const Transitions& t, Eigen::Index n) {
  w.mat("obs", t.obs, n);
  w.mat("next_obs", t.next_obs, n);
  w.ints("actions", std::vector<int64_t>(t.actions.begin(), t.actions.begin() + n));
  w.floats("rewards", t.rewards.data(), {static_cast<hsize_t>(n)});
  w.ints("terminated", std::vector<int64_t>(t.terminated.begin(), t.terminated.begin() + n));
}

void read_transitions(DqnCheckpointReader& r, Transitions& t, Eigen::Index n, int num_actions) {
  r.mat("obs", t.obs, n);
  r.mat("next_obs", t.next_obs, n);
  const std::vector<int64_t> a = r.ints("actions", static_cast<std::size_t>(n));
  const std::vector<float> rw = r.floats("rewards", {static_cast<hsize_t>(n)});
  const std::vector<int64_t> term = r.ints("terminated", static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    require(a[i] >= 0 && a[i] < num_actions, "{}: actions: {} out of range", r.where(), a[i]);
    t.actions[i] = static_cast<int>(a[i]);
    t.rewards[i] = rw[i];
    t.terminated[i] = term[i] != 0;
  }
}

}  // namespace batchirl::rl
