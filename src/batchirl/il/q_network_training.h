// The training loop the Q-network imitation learners share (offline IQ-Learn, RCAL): one network
// Q(s,·) fitted to the train split's expert transitions (s, a, s′, terminated) by minibatch Adam on
// a method's own loss, for a fixed number of steps, with the loss and greedy top-1 on the
// validation split every eval_every steps (reported, never used to stop or select). Observations
// are z-scored on the train split (clipped) or fed raw. What differs between the methods is only
// the loss, passed in as a function of a normalised batch.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "batchirl/data/split.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/model_io.h"
#include "batchirl/nn/network.h"

namespace batchirl::il {

struct QTrainingHistory {
  std::vector<int64_t> steps;      // step of each evaluation (0 = before training)
  std::vector<double> train_loss;  // mean minibatch loss since the previous evaluation (NaN at 0)
  std::vector<double> val_loss;    // the loss on the whole validation split
  std::vector<double> val_top1;    // greedy action match on the validation split
  int64_t steps_run = 0;
};
// As a model file's metadata holds it (NaN as null); from_json fails naming `where`.
nlohmann::json history_to_json(const QTrainingHistory& h);
QTrainingHistory history_from_json(const nlohmann::json& j, const std::string& where);

// The loop's settings, taken from the method's own settings struct.
struct QTrainingSpec {
  std::string who;  // method name, for messages ("iq-learn")
  std::vector<int> hidden;
  nn::AdamSettings adam;
  int batch_size = 32;  // drawn without replacement, capped at the train split's size
  int64_t steps = 0;
  int64_t eval_every = 1;
  bool normalize = true;
  double normalizer_clip = 5.0;
  int64_t target_update_every = 0;  // > 0: a target copy, hard-updated, passed to the loss
  bool needs_starts = false;        // the loss reads the batch's episode starts
};

// One normalised minibatch (or the whole validation split).
struct QBatch {
  nn::ConstMatrixRef<float> x;       // s
  std::span<const int> actions;      // a
  nn::ConstMatrixRef<float> next;    // s′
  std::span<const float> not_done;   // 1 − terminated
  nn::ConstMatrixRef<float> starts;  // episode starts (needs_starts only; else empty)
};
// The loss of a batch; with grads = true it also adds dL/dθ to net.grads() (zeroed by the loop).
// target is the target copy, or nullptr without one.
using QLoss = std::function<double(nn::Network<float>& net, const QBatch& batch,
                                   const nn::Network<float>* target, bool grads)>;

struct TrainedQNetwork {
  nn::Network<float> network;
  nn::Normalizer normalizer;
  QTrainingHistory history;
};

// Network from Pcg64(seed) (arch: one part "q" with |A| outputs), then the minibatches from the
// same stream. Error naming spec.who for an empty, continuous or s′-less split, and for a loss
// that is not finite.
TrainedQNetwork train_q_network(const Split& split, const QTrainingSpec& spec,
                                const nn::Architecture& arch, const QLoss& loss, uint64_t seed,
                                const std::function<void(const QTrainingHistory&)>& progress);

// A Q-network model file (nn/model_io.h; load_policy_file reads it as the greedy policy) whose
// metadata is meta, with "kind" naming the method; load checks the kind, the one-part "q"
// architecture and the normaliser's width, each Error naming the file.
void save_q_network(const std::filesystem::path& path, const nn::Network<float>& network,
                    const nn::Normalizer& normalizer, const nlohmann::json& meta);
struct LoadedQNetwork {
  nn::Network<float> network;
  nn::Normalizer normalizer;
  nlohmann::json meta;
  int obs_dim = 0, num_actions = 0;
};
LoadedQNetwork load_q_network(const std::filesystem::path& path, const std::string& kind);

// Raw observations through a model's normaliser; Error naming who on a width mismatch.
RowMatrixF normalised_observations(const nn::Normalizer& norm, const RowMatrixF& obs, int obs_dim,
                                   const std::string& who);

}  // namespace batchirl::il
