// A feed-forward network of named parts (trunk, heads) over dense layers y = act(x·W + b), with
// every parameter in one flat buffer so that Adam, clipping, Polyak averaging and save/load are a
// single loop. Batched forward caches activations; backward accumulates parameter gradients.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "batchirl/core/rng.h"
#include "batchirl/nn/architecture.h"
#include "batchirl/nn/tensor.h"

namespace batchirl::nn {

// Layer l of a part maps x (batch × in) to act(x·W + b) with W in × out (TF / numpy `x @ W + b`
// convention), stored row-major inside the flat buffer. Free vectors follow all layers.
//
// Composition is explicit: forward(part, input[, extra]) runs one part on what the caller passes
// (for a head, its source part's output), and backward(part, dL/d(output)) returns dL/d(input)
// for that part's input [source | extra]; the caller adds its leading columns into the gradient it
// passes to the source part. No per-sample loops, and no allocation once the batch size is warm.
template <typename T>
class Network {
 public:
  using Mat = RowMatrix<T>;
  using Vec = Vector<T>;
  using MatRef = ConstMatrixRef<T>;

  Network() = default;
  // All parameters zero (for loading); throws Error if arch is invalid.
  explicit Network(const Architecture& arch);
  // Initialised from rng: parts in order, layers in order, W drawn row-major (input i, output o),
  // biases 0, vectors at their init value. Draws are in double, then rounded to T, so a float and
  // a double network from the same seed agree to float precision.
  Network(const Architecture& arch, Pcg64& rng);
  Network(const Architecture& arch, uint64_t seed);

  const Architecture& architecture() const { return arch_; }
  int num_parts() const { return static_cast<int>(parts_.size()); }
  // Index of a part by name; throws Error if there is none.
  int part(std::string_view name) const;
  int input_dim(int part) const { return parts_.at(part).in_dim; }
  int output_dim(int part) const { return parts_.at(part).layers.back().out; }

  // Runs part on input (batch × input_dim(part)), or on [input | extra] for a part with extra_dim.
  // Returns the output (batch × output_dim), valid until the next forward of this part.
  const Mat& forward(int part, const MatRef& input);
  const Mat& forward(int part, const MatRef& input, const MatRef& extra);
  // Runs the chain of sources from the network input to part (none may need an extra input).
  const Mat& forward_from_input(int part, const MatRef& x);
  const Mat& output(int part) const { return parts_.at(part).layers.back().a; }

  // Stateless inference for const users (a Policy's probabilities() const) and threads: the
  // output of part for network input x, computing its sources first; extra is appended to
  // part's own input. Same arithmetic as forward, but allocates its temporaries per call.
  Mat predict(int part, const MatRef& x) const;
  Mat predict(int part, const MatRef& x, const MatRef& extra) const;

  // Given dL/d(output of part) for the batch of its last forward, adds dL/dθ into grads() and
  // returns dL/d(input of part) (batch × input_dim(part)), valid until the next backward of it.
  const Mat& backward(int part, const MatRef& d_output);

  Vec& params() { return params_; }
  const Vec& params() const { return params_; }
  Vec& grads() { return grads_; }
  const Vec& grads() const { return grads_; }
  void zero_grad() { grads_.setZero(); }
  Eigen::Index num_params() const { return params_.size(); }

  // Views into the flat buffers (valid while this network lives and is not reassigned).
  int num_layers(int part) const { return static_cast<int>(parts_.at(part).layers.size()); }
  Eigen::Map<Mat> weight(int part, int layer);
  Eigen::Map<const Mat> weight(int part, int layer) const;
  Eigen::Map<Vec> bias(int part, int layer);
  Eigen::Map<const Vec> bias(int part, int layer) const;
  Eigen::Map<Mat> weight_grad(int part, int layer);
  Eigen::Map<Vec> bias_grad(int part, int layer);
  Eigen::Map<Vec> vector(std::string_view name);
  Eigen::Map<const Vec> vector(std::string_view name) const;
  Eigen::Map<Vec> vector_grad(std::string_view name);

 private:
  struct Layer {
    int in = 0, out = 0;
    Activation act = Activation::kTanh;
    Eigen::Index w_off = 0, b_off = 0;
    Mat a;   // output act(x·W + b), batch × out
    Mat dz;  // dL/d(pre-activation), batch × out
    Mat dx;  // dL/d(layer input), batch × in
  };
  struct Part {
    int source = -1;  // -1 = network input
    int in_dim = 0, extra_dim = 0;
    std::vector<Layer> layers;
    Mat x;  // copy of the part's (concatenated) input, for backward
  };
  struct FreeVector {
    Eigen::Index off = 0, size = 0;
  };

  void layout();
  const Mat& run(Part& p);
  Mat predict_source(int part, const MatRef& x) const;
  Mat predict_layers(int part, Mat h) const;
  Eigen::Index vector_offset(std::string_view name, Eigen::Index* size) const;

  Architecture arch_;
  std::vector<Part> parts_;
  std::vector<FreeVector> vectors_;
  Vec params_, grads_;
};

extern template class Network<float>;
extern template class Network<double>;

}  // namespace batchirl::nn
