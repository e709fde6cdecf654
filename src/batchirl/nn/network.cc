#include "batchirl/nn/network.h"

#include <algorithm>
#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl::nn {

namespace {
// ELU (α = 1) in place: exp(z) − 1 where z ≤ 0 (and NaN), z elsewhere, as
// max(z, 0) + (exp(min(z, 0)) − 1): exp(0) − 1 is 0 and z + 0 is z, 0 + x is x, −0 gives +0 and
// NaN stays NaN, as before. Without a branch on the sign, which random signs mispredict half the
// time, though every element now pays for an exp. The scalar std::exp, not Eigen's vectorised
// one, keeps the bits of every committed result.
template <typename M>
void elu_in_place(M& z) {
  using S = typename M::Scalar;
  S* p = z.data();
  for (Eigen::Index i = 0, n = z.size(); i < n; ++i)
    p[i] = std::max(p[i], S(0)) + (std::exp(std::min(p[i], S(0))) - S(1));
}

// dz = da where a > 0, da·(a + 1) = da·exp(z) elsewhere (ELU's derivative from its output), as
// da·(1 + min(a, 0)): 1 where a > 0 (da·1 is da exactly), 1 + a = a + 1 elsewhere, NaN kept
// (Eigen's min propagates it as std::min), so the bits are the select's. Eigen vectorises min
// and the product; its select is not vectorised and branched on each element's sign, which
// random signs mispredict half the time (about a third of a 2×64 ELU train step, nn_bench).
template <typename M, typename D>
void elu_backward(const M& a, const D& da, M& dz) {
  using S = typename M::Scalar;
  dz = da.array() * (a.array().min(S(0)) + S(1));
}
}  // namespace

template <typename T>
Network<T>::Network(const Architecture& arch) : arch_(arch) {
  arch_.validate();
  layout();
}

template <typename T>
Network<T>::Network(const Architecture& arch, uint64_t seed) {
  Pcg64 rng(seed);
  *this = Network(arch, rng);
}

template <typename T>
Network<T>::Network(const Architecture& arch, Pcg64& rng) : Network(arch) {
  Eigen::MatrixXd w;
  for (int p = 0; p < num_parts(); ++p) {
    for (int l = 0; l < num_layers(p); ++l) {
      const LayerSpec& spec = arch_.parts[p].layers[l];
      const Layer& layer = parts_[p].layers[l];
      w.resize(layer.in, layer.out);
      if (spec.init == Init::kNormc) {
        for (int i = 0; i < layer.in; ++i)
          for (int o = 0; o < layer.out; ++o) w(i, o) = rng.normal();
        for (int o = 0; o < layer.out; ++o) w.col(o) *= spec.gain / w.col(o).norm();
      } else {
        const double limit = spec.gain * std::sqrt(6.0 / (layer.in + layer.out));
        for (int i = 0; i < layer.in; ++i)
          for (int o = 0; o < layer.out; ++o) w(i, o) = rng.uniform(-limit, limit);
      }
      weight(p, l) = w.cast<T>();
    }
  }
}

template <typename T>
void Network<T>::layout() {
  parts_.clear();
  vectors_.clear();
  Eigen::Index off = 0;
  for (int p = 0; p < static_cast<int>(arch_.parts.size()); ++p) {
    const PartSpec& spec = arch_.parts[p];
    Part part;
    part.source = spec.source.empty() ? -1 : arch_.part_index(spec.source);
    part.extra_dim = spec.extra_dim;
    part.in_dim = arch_.part_input_dim(p) - spec.extra_dim;
    int in = arch_.part_input_dim(p);
    for (const LayerSpec& ls : spec.layers) {
      Layer layer;
      layer.in = in;
      layer.out = ls.out;
      layer.act = ls.activation;
      layer.w_off = off;
      off += static_cast<Eigen::Index>(in) * ls.out;
      layer.b_off = off;
      off += ls.out;
      part.layers.push_back(std::move(layer));
      in = ls.out;
    }
    parts_.push_back(std::move(part));
  }
  for (const VectorSpec& v : arch_.vectors) {
    vectors_.push_back({off, v.size});
    off += v.size;
  }
  params_.setZero(off);
  grads_.setZero(off);
  for (std::size_t v = 0; v < vectors_.size(); ++v)
    params_.segment(vectors_[v].off, vectors_[v].size)
        .setConstant(static_cast<T>(arch_.vectors[v].init));
}

template <typename T>
int Network<T>::part(std::string_view name) const {
  int index = arch_.part_index(name);
  require(index >= 0, "network: no part named \"{}\"", name);
  return index;
}

template <typename T>
const typename Network<T>::Mat& Network<T>::forward(int part, const MatRef& input) {
  Part& p = parts_.at(part);
  require(p.extra_dim == 0, "network: part \"{}\" needs an extra input of {} columns",
          arch_.parts[part].name, p.extra_dim);
  require(input.cols() == p.in_dim, "network: part \"{}\" expects {} input columns, got {}",
          arch_.parts[part].name, p.in_dim, input.cols());
  p.x = input;  // resize is a no-op once the batch size is warm
  return run(p);
}

template <typename T>
const typename Network<T>::Mat& Network<T>::forward(int part, const MatRef& input,
                                                    const MatRef& extra) {
  Part& p = parts_.at(part);
  require(input.cols() == p.in_dim && extra.cols() == p.extra_dim && input.rows() == extra.rows(),
          "network: part \"{}\" expects [{} | {}] input columns, got [{} | {}] ({} vs {} rows)",
          arch_.parts[part].name, p.in_dim, p.extra_dim, input.cols(), extra.cols(), input.rows(),
          extra.rows());
  p.x.resize(input.rows(), p.in_dim + p.extra_dim);
  p.x.leftCols(p.in_dim) = input;
  p.x.rightCols(p.extra_dim) = extra;
  return run(p);
}

template <typename T>
const typename Network<T>::Mat& Network<T>::forward_from_input(int part, const MatRef& x) {
  int source = parts_.at(part).source;
  if (source < 0) return forward(part, x);
  forward_from_input(source, x);
  return forward(part, output(source));
}

template <typename T>
typename Network<T>::Mat Network<T>::predict_source(int part, const MatRef& x) const {
  const int source = parts_.at(part).source;
  if (source >= 0) return predict(source, x);
  require(x.cols() == arch_.input_dim, "network: expected {} input columns, got {}",
          arch_.input_dim, x.cols());
  return x;
}

template <typename T>
typename Network<T>::Mat Network<T>::predict(int part, const MatRef& x) const {
  const Part& p = parts_.at(part);
  require(p.extra_dim == 0, "network: part \"{}\" needs an extra input of {} columns",
          arch_.parts[part].name, p.extra_dim);
  return predict_layers(part, predict_source(part, x));
}

template <typename T>
typename Network<T>::Mat Network<T>::predict(int part, const MatRef& x, const MatRef& extra) const {
  const Part& p = parts_.at(part);
  require(extra.cols() == p.extra_dim && extra.rows() == x.rows(),
          "network: part \"{}\" expects an extra input of {} columns and {} rows, got {}x{}",
          arch_.parts[part].name, p.extra_dim, x.rows(), extra.rows(), extra.cols());
  Mat source = predict_source(part, x);
  Mat h(x.rows(), p.in_dim + p.extra_dim);
  h.leftCols(p.in_dim) = source;
  h.rightCols(p.extra_dim) = extra;
  return predict_layers(part, std::move(h));
}

template <typename T>
typename Network<T>::Mat Network<T>::predict_layers(int part, Mat h) const {
  Mat next;
  for (const Layer& layer : parts_.at(part).layers) {
    Eigen::Map<const Mat> w(params_.data() + layer.w_off, layer.in, layer.out);
    Eigen::Map<const Vec> b(params_.data() + layer.b_off, layer.out);
    next.resize(h.rows(), layer.out);
    next.noalias() = h * w;
    next.rowwise() += b.transpose();
    if (layer.act == Activation::kTanh) next = next.array().tanh();
    if (layer.act == Activation::kRelu) next = next.cwiseMax(T(0));
    if (layer.act == Activation::kElu) elu_in_place(next);
    h.swap(next);
  }
  return h;
}

template <typename T>
const typename Network<T>::Mat& Network<T>::run(Part& p) {
  const Eigen::Index batch = p.x.rows();
  for (std::size_t l = 0; l < p.layers.size(); ++l) {
    Layer& layer = p.layers[l];
    const Mat& x = l == 0 ? p.x : p.layers[l - 1].a;
    Eigen::Map<const Mat> w(params_.data() + layer.w_off, layer.in, layer.out);
    Eigen::Map<const Vec> b(params_.data() + layer.b_off, layer.out);
    layer.a.resize(batch, layer.out);
    layer.a.noalias() = x * w;
    layer.a.rowwise() += b.transpose();
    switch (layer.act) {
      case Activation::kIdentity:
        break;
      case Activation::kTanh:
        layer.a = layer.a.array().tanh();
        break;
      case Activation::kRelu:
        layer.a = layer.a.cwiseMax(T(0));
        break;
      case Activation::kElu:
        elu_in_place(layer.a);
        break;
    }
  }
  return p.layers.back().a;
}

template <typename T>
const typename Network<T>::Mat& Network<T>::backward(int part, const MatRef& d_output) {
  Part& p = parts_.at(part);
  const Layer& last = p.layers.back();
  require(d_output.rows() == last.a.rows() && d_output.cols() == last.out,
          "network: backward of part \"{}\" got a {}x{} gradient for a {}x{} output",
          arch_.parts[part].name, d_output.rows(), d_output.cols(), last.a.rows(), last.out);
  for (int l = static_cast<int>(p.layers.size()) - 1; l >= 0; --l) {
    Layer& layer = p.layers[l];
    const Mat& x = l == 0 ? p.x : p.layers[l - 1].a;
    // dL/da of this layer: the caller's gradient for the last layer, else the next layer's dx.
    auto set_dz = [&](const auto& da) {
      switch (layer.act) {
        case Activation::kIdentity:
          layer.dz = da;
          break;
        case Activation::kTanh:  // tanh' = 1 - tanh²
          layer.dz = da.array() * (T(1) - layer.a.array().square());
          break;
        case Activation::kRelu:  // derivative 0 at 0
          layer.dz = (layer.a.array() > T(0)).select(da.array(), T(0));
          break;
        case Activation::kElu:  // elu' = 1 for z > 0, exp(z) = a + 1 otherwise
          elu_backward(layer.a, da, layer.dz);
          break;
      }
    };
    if (l + 1 == static_cast<int>(p.layers.size()))
      set_dz(d_output);
    else
      set_dz(p.layers[l + 1].dx);
    Eigen::Map<const Mat> w(params_.data() + layer.w_off, layer.in, layer.out);
    Eigen::Map<Mat> gw(grads_.data() + layer.w_off, layer.in, layer.out);
    Eigen::Map<Vec> gb(grads_.data() + layer.b_off, layer.out);
    gw.noalias() += x.transpose() * layer.dz;
    gb += layer.dz.colwise().sum().transpose();
    layer.dx.resize(layer.dz.rows(), layer.in);
    layer.dx.noalias() = layer.dz * w.transpose();
  }
  return p.layers.front().dx;
}

template <typename T>
Eigen::Map<typename Network<T>::Mat> Network<T>::weight(int part, int layer) {
  const Layer& l = parts_.at(part).layers.at(layer);
  return Eigen::Map<Mat>(params_.data() + l.w_off, l.in, l.out);
}

template <typename T>
Eigen::Map<const typename Network<T>::Mat> Network<T>::weight(int part, int layer) const {
  const Layer& l = parts_.at(part).layers.at(layer);
  return Eigen::Map<const Mat>(params_.data() + l.w_off, l.in, l.out);
}

template <typename T>
Eigen::Map<typename Network<T>::Vec> Network<T>::bias(int part, int layer) {
  const Layer& l = parts_.at(part).layers.at(layer);
  return Eigen::Map<Vec>(params_.data() + l.b_off, l.out);
}

template <typename T>
Eigen::Map<const typename Network<T>::Vec> Network<T>::bias(int part, int layer) const {
  const Layer& l = parts_.at(part).layers.at(layer);
  return Eigen::Map<const Vec>(params_.data() + l.b_off, l.out);
}

template <typename T>
Eigen::Map<typename Network<T>::Mat> Network<T>::weight_grad(int part, int layer) {
  const Layer& l = parts_.at(part).layers.at(layer);
  return Eigen::Map<Mat>(grads_.data() + l.w_off, l.in, l.out);
}

template <typename T>
Eigen::Map<typename Network<T>::Vec> Network<T>::bias_grad(int part, int layer) {
  const Layer& l = parts_.at(part).layers.at(layer);
  return Eigen::Map<Vec>(grads_.data() + l.b_off, l.out);
}

template <typename T>
Eigen::Index Network<T>::vector_offset(std::string_view name, Eigen::Index* size) const {
  for (std::size_t v = 0; v < vectors_.size(); ++v) {
    if (arch_.vectors[v].name == name) {
      *size = vectors_[v].size;
      return vectors_[v].off;
    }
  }
  fail("network: no vector named \"{}\"", name);
}

template <typename T>
Eigen::Map<typename Network<T>::Vec> Network<T>::vector(std::string_view name) {
  Eigen::Index size;
  Eigen::Index off = vector_offset(name, &size);
  return Eigen::Map<Vec>(params_.data() + off, size);
}

template <typename T>
Eigen::Map<const typename Network<T>::Vec> Network<T>::vector(std::string_view name) const {
  Eigen::Index size;
  Eigen::Index off = vector_offset(name, &size);
  return Eigen::Map<const Vec>(params_.data() + off, size);
}

template <typename T>
Eigen::Map<typename Network<T>::Vec> Network<T>::vector_grad(std::string_view name) {
  Eigen::Index size;
  Eigen::Index off = vector_offset(name, &size);
  return Eigen::Map<Vec>(grads_.data() + off, size);
}

template class Network<float>;
template class Network<double>;

}  // namespace batchirl::nn
