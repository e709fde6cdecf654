// The training loop the Q-network imitation learners share (offline IQ-Learn, RCAL, AVRIL,
// ValueDICE, EDM): one network Q(s,·) fitted to the train split's expert transitions
// (s, a, s′, terminated; s′ only where the method reads it) by minibatch Adam on a method's own
// loss, for a fixed number of steps, with the loss and greedy top-1 on the validation split every
// eval_every steps (reported, never used to stop or select). Observations are z-scored on the
// train split (clipped) or fed raw. What differs between the methods is only the loss, passed in
// as a function of a normalised batch.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/core/settings.h"
#include "batchirl/data/split.h"
#include "batchirl/il/online_selection.h"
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
  SelectionRecord selection;  // online selection's (empty when off)
  bool selected() const { return !selection.empty(); }
};
// As a model file's metadata holds it (NaN as null); from_json fails naming `where`.
nlohmann::json history_to_json(const QTrainingHistory& h);
QTrainingHistory history_from_json(const nlohmann::json& j, const std::string& where);

// Online selection (QSelection, il/online_selection.h) rates only this network: a method's other
// networks (AVRIL's reward encoder, ValueDICE's ν) are the last ones.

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
  bool needs_next = true;  // false: s′ is neither required nor passed (QBatch::next empty)
};

// The loop's own settings checks, each Error naming the key as the method's table spells it
// ("adam.lr: must be > 0, got 0"; the caller adds the table path in front).
void validate(const QTrainingSpec& spec);

// The network these learners share: obs_dim inputs, ELU hidden layers, num_actions linear outputs
// of gain 1 (Q-values, logits or scores must be free to reach their scale quickly), one part
// named "q". `who` names the network in the validation error.
nn::Architecture elu_q_architecture(const std::vector<int>& hidden, int obs_dim, int num_actions,
                                    const std::string& who);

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
                                const std::function<void(const QTrainingHistory&)>& progress,
                                const QSelection& selection = {});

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

// A method's model (settings, network, normalizer, obs_dim, num_actions, history) from a trained
// network, and its model file with metadata {kind, settings, history} back.
template <typename Model, typename Settings>
Model q_model_from(TrainedQNetwork&& trained, const Settings& s, const Split& split) {
  Model m;
  m.settings = s;
  m.obs_dim = split.train.obs_dim();
  m.num_actions = split.train.num_actions;
  m.network = std::move(trained.network);
  m.normalizer = std::move(trained.normalizer);
  m.history = std::move(trained.history);
  return m;
}
template <typename Model>
void save_q_model(const std::filesystem::path& path, const Model& m, const std::string& kind) {
  save_q_network(path, m.network, m.normalizer,
                 {{"kind", kind},
                  {"settings", settings_to_json(m.settings)},
                  {"history", history_to_json(m.history)}});
}
template <typename Model>
Model load_q_model(const std::filesystem::path& path, const std::string& kind) {
  LoadedQNetwork loaded = load_q_network(path, kind);
  const std::string where = path.string() + ": metadata";
  Model m;
  require(loaded.meta.contains("settings"), "{}: settings: missing", where);
  m.settings =
      settings_from_json<decltype(m.settings)>(loaded.meta["settings"], where + ": settings");
  m.network = std::move(loaded.network);
  m.normalizer = std::move(loaded.normalizer);
  m.obs_dim = loaded.obs_dim;
  m.num_actions = loaded.num_actions;
  if (loaded.meta.contains("history") && loaded.meta["history"].is_object())
    m.history = history_from_json(loaded.meta["history"], where);
  return m;
}

// Raw observations through a model's normaliser; Error naming who on a width mismatch.
RowMatrixF normalised_observations(const nn::Normalizer& norm, const RowMatrixF& obs, int obs_dim,
                                   const std::string& who);

}  // namespace batchirl::il
