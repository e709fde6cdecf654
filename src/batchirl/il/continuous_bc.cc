#include "batchirl/il/continuous_bc.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "batchirl/core/error.h"
#include "batchirl/core/json_read.h"
#include "batchirl/core/progress.h"
#include "batchirl/core/rng.h"
#include "batchirl/core/settings.h"
#include "batchirl/data/normalizer.h"
#include "batchirl/data/validation.h"
#include "batchirl/nn/losses.h"

namespace batchirl::il {

namespace {

using nlohmann::json;

constexpr Eigen::Index kBcEvalChunk = 8192;  // validation rows per forward pass (bounds memory)
constexpr double kBcMinStd = 1e-6;           // floor of the fitted σ (a perfect fit has none)

void check_box_dataset(const Dataset& data, const char* which) {
  require(data.num_transitions() > 0, "bc: the {} split is empty", which);
  require(data.action_kind == ActionKind::kContinuous,
          "bc (continuous): the {} split has discrete actions", which);
  require(data.obs_dim() > 0 && data.act_dim() > 0,
          "bc: the {} split has {} observation and {} action columns", which, data.obs_dim(),
          data.act_dim());
  require(data.continuous_actions.rows() == data.num_transitions() &&
              data.observations.rows() == data.num_transitions(),
          "bc: the {} split has {} transitions but {} observation and {} action rows", which,
          data.num_transitions(), data.observations.rows(), data.continuous_actions.rows());
  batchirl::validate(data, "bc dataset");
}

json bc_history_json(const ContinuousBcHistory& h) {
  json train = json::array(), val = json::array();
  for (double x : h.train_loss) train.push_back(finite_or_null(x));
  for (double x : h.val_mse) val.push_back(finite_or_null(x));
  return json{{"iterations", h.iterations},
              {"train_loss", train},
              {"val_mse", val},
              {"iterations_run", h.iterations_run},
              {"best_iteration", h.best_iteration},
              {"best_val_mse", finite_or_null(h.best_val_mse)},
              {"stopped_early", h.stopped_early},
              {"overlapping_split", h.overlapping_split},
              {"train_transitions", h.train_transitions},
              {"validation_transitions", h.validation_transitions}};
}

ContinuousBcHistory bc_history_from(const json& j) {
  ContinuousBcHistory h;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto numbers = [&](const char* key) {
    std::vector<double> v;
    for (const auto& x : j.at(key)) v.push_back(number_or(x, nan));
    return v;
  };
  h.iterations = j.at("iterations").get<std::vector<int64_t>>();
  h.train_loss = numbers("train_loss");
  h.val_mse = numbers("val_mse");
  h.iterations_run = j.at("iterations_run").get<int64_t>();
  h.best_iteration = j.at("best_iteration").get<int64_t>();
  h.best_val_mse = number_or(j.at("best_val_mse"), nan);
  h.stopped_early = j.at("stopped_early").get<bool>();
  h.overlapping_split = j.at("overlapping_split").get<bool>();
  h.train_transitions = j.at("train_transitions").get<int>();
  h.validation_transitions = j.at("validation_transitions").get<int>();
  return h;
}

// Full-set MSE in chunks (each chunk's mean weighted by its rows), with the network as it is.
double full_mse(nn::Network<float>& net, int part, const RowMatrixF& x, const RowMatrixF& a,
                RowMatrixF& scratch) {
  double total = 0;
  const Eigen::Index n = x.rows();
  for (Eigen::Index begin = 0; begin < n; begin += kBcEvalChunk) {
    const Eigen::Index rows = std::min(kBcEvalChunk, n - begin);
    const auto& mu = net.forward(part, x.middleRows(begin, rows));
    const double m = nn::mse<float>(mu, a.middleRows(begin, rows), scratch);
    total += m * static_cast<double>(rows) / static_cast<double>(n);
  }
  return total;
}

}  // namespace

nn::Architecture continuous_bc_architecture(const TrilSettings& s, int obs_dim, int act_dim) {
  require(obs_dim > 0 && act_dim > 0, "bc: obs_dim and act_dim must be > 0, got {}, {}", obs_dim,
          act_dim);
  nn::Architecture arch;
  arch.input_dim = obs_dim;
  nn::PartSpec mean{"mean", "", 0, {}};
  for (int h : s.hidden) mean.layers.push_back({h, nn::Activation::kTanh, nn::Init::kNormc, 1.0});
  mean.layers.push_back({s.feature_dim, nn::Activation::kTanh, nn::Init::kNormc, 1.0});
  mean.layers.push_back({act_dim, nn::Activation::kIdentity, nn::Init::kNormc, s.head_gain});
  arch.parts.push_back(mean);
  arch.vectors.push_back({"log_std", act_dim, 0.0});
  arch.validate("bc architecture");
  return arch;
}

ContinuousBcModel train_continuous_bc(const Split& split, const TrilSettings& s) {
  validate(s);
  require(s.stopping != TrilStopping::kKFold,
          "bc: tril.stopping = \"kfold\" is for discrete actions; a Box dataset uses validation or "
          "fixed");
  check_box_dataset(split.train, "train");
  check_box_dataset(split.validation, "validation");
  const int obs_dim = split.train.obs_dim(), act_dim = split.train.act_dim();
  require(split.validation.obs_dim() == obs_dim && split.validation.act_dim() == act_dim,
          "bc: the validation split ({} obs, {} action dims) does not match the train split ({}, "
          "{})",
          split.validation.obs_dim(), split.validation.act_dim(), obs_dim, act_dim);

  ContinuousBcModel model;
  model.settings = s;
  model.obs_dim = obs_dim;
  model.act_dim = act_dim;
  const Normalizer fitted = Normalizer::fit(split.train);
  model.normalizer = nn::make_normalizer(fitted.mean, fitted.std, s.normalizer_clip);
  ContinuousBcHistory& hist = model.history;
  hist.overlapping_split = split.overlapping;
  hist.train_transitions = static_cast<int>(split.train.num_transitions());
  hist.validation_transitions = static_cast<int>(split.validation.num_transitions());

  RowMatrixF x_train = split.train.observations, x_val = split.validation.observations;
  model.normalizer.apply(x_train);
  model.normalizer.apply(x_val);
  const RowMatrixF& a_train = split.train.continuous_actions;
  const RowMatrixF& a_val = split.validation.continuous_actions;

  // The same streams as discrete BC (il/tril.cc): initialisation 1, batches 2.
  Pcg64 init_rng = seeded_stream(s.seed, 1), batch_rng = seeded_stream(s.seed, 2);
  nn::Network<float>& net = model.network;
  net = nn::Network<float>(continuous_bc_architecture(s, obs_dim, act_dim), init_rng);
  const int part = net.part("mean");
  nn::Adam<float> adam(s.adam, net.num_params());

  const int batch = s.batch_size;
  const Eigen::Index n_train = x_train.rows();
  RowMatrixF bx(batch, obs_dim), ba(batch, act_dim), d_mu, scratch;
  double train_sum = 0.0;
  int64_t train_count = 0;
  Progress progress("bc", static_cast<uint64_t>(s.max_iterations), s.quiet);

  auto evaluate = [&](int64_t iteration) -> double {
    const double val = full_mse(net, part, x_val, a_val, scratch);
    hist.iterations.push_back(iteration);
    hist.train_loss.push_back(train_count > 0 ? train_sum / static_cast<double>(train_count)
                                              : std::numeric_limits<double>::quiet_NaN());
    hist.val_mse.push_back(val);
    train_sum = 0;
    train_count = 0;
    progress.update(static_cast<uint64_t>(iteration), fmt::format("val mse {:.5f}", val));
    return val;
  };
  auto step = [&] {
    for (int b = 0; b < batch; ++b) {
      const auto i = static_cast<Eigen::Index>(batch_rng.below(static_cast<uint64_t>(n_train)));
      bx.row(b) = x_train.row(i);
      ba.row(b) = a_train.row(i);
    }
    net.zero_grad();
    train_sum += nn::mse<float>(net.forward(part, bx), ba, d_mu);
    ++train_count;
    net.backward(part, d_mu);
    adam.step(net.params(), net.grads());
  };
  auto keep = [&](int64_t iteration, double val) {
    hist.best_iteration = iteration;
    hist.best_val_mse = val;
  };
  // The loop and its rule for the kept weights are discrete BC's (il/tril.h run_stopping_loop).
  const StoppingLoopResult loop = run_stopping_loop(net, s, step, evaluate, keep);
  hist.iterations_run = loop.iterations_run;
  hist.stopped_early = loop.stopped_early;

  // σ: the maximum-likelihood value given μ, the RMS residual per dimension on the train split.
  Eigen::VectorXd sum_sq = Eigen::VectorXd::Zero(act_dim);
  for (Eigen::Index begin = 0; begin < n_train; begin += kBcEvalChunk) {
    const Eigen::Index rows = std::min(kBcEvalChunk, n_train - begin);
    const auto& mu = net.forward(part, x_train.middleRows(begin, rows));
    sum_sq +=
        (mu - a_train.middleRows(begin, rows)).cast<double>().colwise().squaredNorm().transpose();
  }
  auto log_std = net.vector("log_std");
  for (int d = 0; d < act_dim; ++d) {
    const double rms = std::sqrt(sum_sq[d] / static_cast<double>(n_train));
    log_std[d] = static_cast<float>(std::log(std::max(rms, kBcMinStd)));
  }
  progress.finish(
      fmt::format("best val mse {:.5f} at iteration {}", hist.best_val_mse, hist.best_iteration));
  return model;
}

std::shared_ptr<rl::GaussianPolicy> ContinuousBcModel::policy() const {
  return std::make_shared<rl::GaussianPolicy>(network, normalizer);
}

void save_continuous_bc(const std::filesystem::path& path, const ContinuousBcModel& model) {
  nn::ModelExtras extras;
  extras.normalizer = model.normalizer;
  extras.metadata = json{{"kind", "gaussian"},
                         {"trained_by", "bc"},
                         {"obs_dim", model.obs_dim},
                         {"act_dim", model.act_dim},
                         {"settings", settings_to_json(model.settings)},
                         {"history", bc_history_json(model.history)}}
                        .dump();
  nn::save_model<float>(path, model.network, extras);
}

ContinuousBcModel load_continuous_bc(const std::filesystem::path& path) {
  const std::string where = path.string();
  nn::LoadedModel<float> loaded = nn::load_model<float>(path);
  json meta;
  try {
    meta = json::parse(loaded.extras.metadata);
  } catch (const json::exception&) {
    fail("{}: metadata: not JSON, so not a bc model", where);
  }
  require(meta.is_object() && meta.value("kind", "") == "gaussian" &&
              meta.value("trained_by", "") == "bc",
          "{}: metadata: not a bc (continuous) model", where);
  require(meta.contains("settings"), "{}: metadata.settings: missing", where);
  require(loaded.extras.normalizer.has_value(), "{}: no normalizer", where);
  ContinuousBcModel m;
  m.settings = settings_from_json<TrilSettings>(meta.at("settings"), where + ": metadata.settings");
  try {
    m.obs_dim = meta.at("obs_dim").get<int>();
    m.act_dim = meta.at("act_dim").get<int>();
    m.history = bc_history_from(meta.at("history"));
  } catch (const json::exception& e) {
    fail("{}: metadata: {}", where, e.what());
  }
  nn::Architecture expected;
  try {
    expected = continuous_bc_architecture(m.settings, m.obs_dim, m.act_dim);
  } catch (const Error& e) {
    fail("{}: metadata: {}", where, e.what());
  }
  require(loaded.network.architecture() == expected,
          "{}: the network does not fit the recorded settings and dimensions", where);
  m.network = std::move(loaded.network);
  m.normalizer = *loaded.extras.normalizer;
  return m;
}

}  // namespace batchirl::il
