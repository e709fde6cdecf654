#include "batchirl/irl/basis_feature_map.h"

#include <cmath>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/env/env.h"

namespace batchirl::irl {
namespace {
using nlohmann::json;

json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    std::vector<double> row(static_cast<std::size_t>(m.cols()));
    for (Eigen::Index c = 0; c < m.cols(); ++c) row[static_cast<std::size_t>(c)] = m(r, c);
    rows.push_back(row);
  }
  return rows;
}

json vector_json(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

// Largest |stored − refitted| of one parameter; a shape mismatch is an error.
double compare(const json& stored, const Eigen::MatrixXd& fitted, const std::string& where,
               const char* key) {
  require(stored.contains(key), "{}: missing '{}'", where, key);
  std::vector<std::vector<double>> rows;
  try {
    rows = stored.at(key).get<std::vector<std::vector<double>>>();
  } catch (const json::exception&) {
    fail("{}.{}: expected a list of rows of numbers", where, key);
  }
  require(static_cast<Eigen::Index>(rows.size()) == fitted.rows(), "{}.{}: {} rows, expected {}",
          where, key, rows.size(), fitted.rows());
  double worst = 0.0;
  for (Eigen::Index r = 0; r < fitted.rows(); ++r) {
    const auto& row = rows[static_cast<std::size_t>(r)];
    require(static_cast<Eigen::Index>(row.size()) == fitted.cols(),
            "{}.{}: row {} has {} values, expected {}", where, key, r, row.size(), fitted.cols());
    for (Eigen::Index c = 0; c < fitted.cols(); ++c)
      worst = std::max(worst, std::abs(row[static_cast<std::size_t>(c)] - fitted(r, c)));
  }
  return worst;
}

double compare_vector(const json& stored, const Eigen::VectorXd& fitted, const std::string& where,
                      const char* key) {
  require(stored.contains(key), "{}: missing '{}'", where, key);
  std::vector<double> v;
  try {
    v = stored.at(key).get<std::vector<double>>();
  } catch (const json::exception&) {
    fail("{}.{}: expected a list of numbers", where, key);
  }
  require(static_cast<Eigen::Index>(v.size()) == fitted.size(), "{}.{}: {} values, expected {}",
          where, key, v.size(), fitted.size());
  double worst = 0.0;
  for (Eigen::Index i = 0; i < fitted.size(); ++i)
    worst = std::max(worst, std::abs(v[static_cast<std::size_t>(i)] - fitted[i]));
  return worst;
}

// Box bounds may be ±inf (unbounded coordinates), which JSON numbers cannot hold: "inf"/"-inf".
json bounds_json(const std::vector<float>& v) {
  json out = json::array();
  for (float x : v) {
    if (std::isfinite(x)) {
      out.push_back(x);
    } else {
      out.push_back(std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf"));
    }
  }
  return out;
}

std::vector<float> bounds_from_json(const json& j, const std::string& where, const char* key) {
  require(j.contains(key) && j.at(key).is_array(), "{}.{}: expected a list", where, key);
  std::vector<float> out;
  for (const json& x : j.at(key)) {
    if (x.is_number()) {
      out.push_back(x.get<float>());
    } else if (x == "inf" || x == "-inf") {
      out.push_back(x == "inf" ? std::numeric_limits<float>::infinity()
                               : -std::numeric_limits<float>::infinity());
    } else {
      fail("{}.{}: {} is neither a number nor \"inf\"/\"-inf\"", where, key, x.dump());
    }
  }
  return out;
}

template <typename T>
T get(const json& j, const char* key, const std::string& where) {
  require(j.contains(key), "{}: missing '{}'", where, key);
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    fail("{}.{}: wrong type ({})", where, key, j.at(key).dump());
  }
}

BasisFeatures fit(const BasisRecipe& r) {
  require(r.num_actions >= 1, "basis '{}' for {}: num_actions must be >= 1", r.kind, r.env_id);
  if (r.kind == "gaussian")
    return BasisFeatures::gaussian_kernel(r.obs_low, r.obs_high, r.num_actions, r.gaussian);
  if (r.kind == "fourier")
    return BasisFeatures::random_fourier(r.obs_low, r.obs_high, r.num_actions, r.fourier);
  fail("basis for {}: unknown kind '{}' (expected gaussian or fourier)", r.env_id, r.kind);
}

}  // namespace

BasisRecipe basis_recipe_for_env(const std::string& env_id, uint64_t seed) {
  BasisRecipe r;
  r.env_id = env_id;
  if (env_id == "MountainCar-v0") {
    r.kind = "gaussian";
  } else if (env_id == "CartPole-v0" || env_id == "CartPole-v1" || env_id == "Acrobot-v1") {
    r.kind = "fourier";
  } else {
    fail(
        "basis features: no hand-made basis for env_id '{}' (known: MountainCar-v0, CartPole-v0, "
        "CartPole-v1, Acrobot-v1); use features = \"tril\" instead",
        env_id);
  }
  const EnvSpec spec = env_spec(env_id);
  r.obs_low = spec.obs_low;
  r.obs_high = spec.obs_high;
  r.num_actions = spec.num_actions;
  r.gaussian.seed = seed;
  r.fourier.seed = seed;
  return r;
}

BasisFeatureMap::BasisFeatureMap(const BasisRecipe& recipe)
    : recipe_(recipe), basis_(fit(recipe)) {}

void BasisFeatureMap::features(const RowMatrixF& obs, std::span<const int32_t> actions,
                               RowMatrixD& out) const {
  require(obs.cols() == obs_dim(), "basis features: observations have {} columns, expected {}",
          obs.cols(), obs_dim());
  require(static_cast<Eigen::Index>(actions.size()) == obs.rows(),
          "basis features: {} observations but {} actions", obs.rows(), actions.size());
  const int k = basis_.state_dim();
  out = RowMatrixD::Zero(obs.rows(), dim());
  Eigen::VectorXd x(obs.cols());
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    const int a = actions[static_cast<std::size_t>(i)];
    require(a >= 0 && a < num_actions(), "basis features: action {} out of range [0, {})", a,
            num_actions());
    x = obs.row(i).transpose().cast<double>();
    out.row(i).segment(static_cast<Eigen::Index>(a) * k, k) = basis_.state_features(x).transpose();
  }
}

json BasisFeatureMap::to_json() const {
  json j = {{"env_id", recipe_.env_id},
            {"kind", recipe_.kind},
            {"obs_low", bounds_json(recipe_.obs_low)},
            {"obs_high", bounds_json(recipe_.obs_high)},
            {"num_actions", recipe_.num_actions},
            {"mean", vector_json(basis_.mean())},
            {"scale", vector_json(basis_.scale())}};
  if (recipe_.kind == "gaussian") {
    const GaussianKernelSettings& g = recipe_.gaussian;
    j["settings"] = {{"components", g.components},
                     {"fit_samples", g.fit_samples},
                     {"kmeans_iterations", g.kmeans_iterations},
                     {"seed", g.seed}};
    j["centres"] = matrix_json(basis_.centres());
    j["sigma"] = basis_.sigma();
  } else {
    const RandomFourierSettings& f = recipe_.fourier;
    j["settings"] = {{"gammas", f.gammas},
                     {"components_per_gamma", f.components_per_gamma},
                     {"fit_samples", f.fit_samples},
                     {"seed", f.seed}};
    j["weights"] = matrix_json(basis_.weights());
    j["offsets"] = vector_json(basis_.offsets());
  }
  return j;
}

BasisFeatureMap BasisFeatureMap::from_json(const json& j, const std::string& where) {
  require(j.is_object(), "{}: expected an object", where);
  BasisRecipe r;
  r.env_id = get<std::string>(j, "env_id", where);
  r.kind = get<std::string>(j, "kind", where);
  r.obs_low = bounds_from_json(j, where, "obs_low");
  r.obs_high = bounds_from_json(j, where, "obs_high");
  r.num_actions = get<int>(j, "num_actions", where);
  const json s = get<json>(j, "settings", where);
  const std::string sw = where + ".settings";
  if (r.kind == "gaussian") {
    r.gaussian.components = get<int>(s, "components", sw);
    r.gaussian.fit_samples = get<int>(s, "fit_samples", sw);
    r.gaussian.kmeans_iterations = get<int>(s, "kmeans_iterations", sw);
    r.gaussian.seed = get<uint64_t>(s, "seed", sw);
  } else if (r.kind == "fourier") {
    r.fourier.gammas = get<std::vector<double>>(s, "gammas", sw);
    r.fourier.components_per_gamma = get<int>(s, "components_per_gamma", sw);
    r.fourier.fit_samples = get<int>(s, "fit_samples", sw);
    r.fourier.seed = get<uint64_t>(s, "seed", sw);
  }
  BasisFeatureMap m(r);  // errors on an unknown kind
  double worst = std::max(compare_vector(j, m.basis_.mean(), where, "mean"),
                          compare_vector(j, m.basis_.scale(), where, "scale"));
  if (r.kind == "gaussian") {
    worst = std::max(worst, compare(j, m.basis_.centres(), where, "centres"));
    worst = std::max(worst, std::abs(get<double>(j, "sigma", where) - m.basis_.sigma()));
  } else {
    worst = std::max(worst, compare(j, m.basis_.weights(), where, "weights"));
    worst = std::max(worst, compare_vector(j, m.basis_.offsets(), where, "offsets"));
  }
  require(worst <= 1e-9,
          "{}: refitting the basis from its recipe gives different parameters (max |diff| {:.3g}); "
          "the file was written by a different version of the basis code",
          where, worst);
  return m;
}

}  // namespace batchirl::irl
