#include "batchirl/nn/network.h"

#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "batchirl/core/error.h"
#include "batchirl/nn/adam.h"
#include "batchirl/nn/gradcheck.h"
#include "batchirl/nn/losses.h"

// Counts malloc calls while enabled, to prove a warm train step allocates nothing. glibc lets a
// program replace malloc; __libc_malloc is the allocator it replaces, so free() stays consistent.
// Not under AddressSanitizer, whose runtime owns malloc (a second definition crashes it before
// main): the sanitizer build (scripts/test-sanitized) skips the allocation test.
#if defined(__SANITIZE_ADDRESS__)
#define BATCHIRL_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define BATCHIRL_UNDER_ASAN 1
#endif
#endif
#if defined(__GLIBC__) && !defined(BATCHIRL_UNDER_ASAN)
#define BATCHIRL_COUNT_MALLOCS 1
extern "C" void* __libc_malloc(std::size_t size);
namespace {
std::atomic<bool> g_count_mallocs{false};
std::atomic<long> g_mallocs{0};
}  // namespace
extern "C" void* malloc(std::size_t size) {
  if (g_count_mallocs.load(std::memory_order_relaxed))
    g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
#endif

namespace batchirl::nn {
namespace {

using MatD = RowMatrix<double>;
using testing::expect_gradient;

MatD random_weights(Pcg64& rng, int rows, int cols, double scale = 1.0) {
  MatD m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = scale * rng.normal();
  return m;
}

Architecture two_layer(Activation a1, Activation a2) {
  Architecture arch;
  arch.input_dim = 3;
  arch.parts.push_back(
      {"net", "", 0, {{5, a1, Init::kNormc, 1.0}, {4, a2, Init::kGlorotUniform, 1.0}}});
  return arch;
}

// L = Σ R ⊙ output for a fixed random R, so dL/d(output) = R: exercises every weight and input.
void check_part_gradients(Activation a1, Activation a2, const char* name) {
  Network<double> net(two_layer(a1, a2), 7);
  Pcg64 rng(11);
  net.params() += random_weights(rng, static_cast<int>(net.num_params()), 1, 0.1);  // nonzero b
  MatD x = random_weights(rng, 6, 3);
  const MatD r = random_weights(rng, 6, 4);
  auto loss = [&] { return net.forward(0, x).cwiseProduct(r).sum(); };
  loss();
  net.zero_grad();
  const MatD dx = net.backward(0, r);
  const Vector<double> grads = net.grads();
  expect_gradient(loss, net.params().data(), grads.data(), net.num_params(),
                  std::string(name) + " dθ");
  expect_gradient(loss, x.data(), dx.data(), x.size(), std::string(name) + " dx");
}

TEST(NnNetworkTest, GradientsTanhThenIdentity) {
  check_part_gradients(Activation::kTanh, Activation::kIdentity, "tanh/identity");
}
TEST(NnNetworkTest, GradientsReluThenTanh) {
  check_part_gradients(Activation::kRelu, Activation::kTanh, "relu/tanh");
}
TEST(NnNetworkTest, GradientsEluThenIdentity) {
  check_part_gradients(Activation::kElu, Activation::kIdentity, "elu/identity");
}
TEST(NnNetworkTest, GradientsIdentityThenRelu) {
  check_part_gradients(Activation::kIdentity, Activation::kRelu, "identity/relu");
}

// ELU and its derivative keep the bits of the Eigen select expressions they replaced (session 18,
// for speed), on every kind of float: ±0, denormals, ±inf, NaN, and values either side of 0.
// One 1→1 ELU layer with weight 1 and bias −0 is exact (x·1 = x, x + −0 = x), so forward gives
// elu(x) and backward gives dz itself.
TEST(NnNetworkTest, EluKeepsTheBitsOfTheSelectItReplaced) {
  std::vector<float> xs = {-100.0f,
                           -20.0f,
                           -1.0f,
                           -1e-8f,
                           -0.0f,
                           0.0f,
                           1e-8f,
                           1.0f,
                           20.0f,
                           100.0f,
                           -1e-40f,
                           1e-40f,
                           -std::numeric_limits<float>::infinity(),
                           std::numeric_limits<float>::infinity(),
                           std::numeric_limits<float>::quiet_NaN()};
  Pcg64 rng(3);
  for (int i = 0; i < 2000; ++i) xs.push_back(static_cast<float>(rng.normal() * 3.0));
  const auto n = static_cast<Eigen::Index>(xs.size());
  Architecture arch;
  arch.input_dim = 1;
  PartSpec part;
  part.name = "elu";
  part.layers.push_back({1, Activation::kElu, Init::kNormc, 1.0});
  arch.parts.push_back(part);
  Network<float> net(arch, 1);
  net.weight(0, 0)(0, 0) = 1.0f;
  net.bias(0, 0)[0] = -0.0f;
  RowMatrix<float> x(n, 1), g(n, 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    x(i, 0) = xs[static_cast<std::size_t>(i)];
    g(i, 0) = static_cast<float>(rng.normal());
  }
  g(0, 0) = std::numeric_limits<float>::quiet_NaN();
  const RowMatrix<float> a = net.forward(0, x);
  const RowMatrix<float> want_a =
      (x.array() > 0.0f).select(x.array(), x.array().min(0.0f).exp() - 1.0f).matrix();
  net.zero_grad();
  const RowMatrix<float> dz = net.backward(0, g);
  const RowMatrix<float> want_dz =
      (a.array() > 0.0f).select(g.array(), g.array() * (a.array() + 1.0f)).matrix();
  auto same = [](float u, float v) {
    return (std::isnan(u) && std::isnan(v)) ||
           std::bit_cast<uint32_t>(u) == std::bit_cast<uint32_t>(v);
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    EXPECT_TRUE(same(a(i, 0), want_a(i, 0))) << "x = " << x(i, 0) << ": " << a(i, 0);
    EXPECT_TRUE(same(dz(i, 0), want_dz(i, 0))) << "x = " << x(i, 0) << ": " << dz(i, 0);
  }
  // predict (the const path) too.
  const RowMatrix<float> p = net.predict(0, x);
  for (Eigen::Index i = 0; i < n; ++i) EXPECT_TRUE(same(p(i, 0), want_a(i, 0))) << x(i, 0);
}

TEST(NnNetworkTest, BackwardAccumulatesUntilZeroGrad) {
  Network<double> net(two_layer(Activation::kTanh, Activation::kIdentity), 3);
  Pcg64 rng(5);
  MatD x = random_weights(rng, 4, 3), r = random_weights(rng, 4, 4);
  net.forward(0, x);
  net.backward(0, r);
  const Vector<double> once = net.grads();
  net.backward(0, r);
  EXPECT_LT((net.grads() - 2 * once).norm(), 1e-12 * once.norm());
  net.zero_grad();
  EXPECT_EQ(net.grads().norm(), 0.0);
}

// TRIL's shape: trunk → (action logits, CE) and ([trunk | onehot(a)] → Gaussian mean with a free
// log-std, NLL), total = CE + λ·NLL; the trunk receives both heads' input gradients summed.
struct TrilLike {
  Architecture arch;
  TrilLike() {
    arch.input_dim = 3;
    arch.parts.push_back({"trunk", "", 0, {{6, Activation::kTanh}, {4, Activation::kTanh}}});
    arch.parts.push_back(mlp_part("action", {}, 3, Activation::kTanh, 0.5, "trunk"));
    arch.parts.push_back(mlp_part("transition", {5}, 2, Activation::kTanh, 0.5, "trunk", 3));
    arch.vectors.push_back({"log_std", 2, 0.0});
  }
};

TEST(NnNetworkTest, ComposedTrunkAndHeadsGradients) {
  Network<double> net(TrilLike().arch, 21);
  Pcg64 rng(4);
  net.vector("log_std") << 0.3, -0.2;
  const int batch = 5;
  MatD x = random_weights(rng, batch, 3);
  const std::vector<int> actions = {0, 2, 1, 1, 0};
  MatD onehot, next = random_weights(rng, batch, 2, 0.5);
  one_hot<double>(actions, 3, onehot);
  const double lambda = 1.4;
  const int trunk = net.part("trunk"), act = net.part("action"), trans = net.part("transition");
  MatD d_logits, d_mean, d_trunk;
  Vector<double> d_log_std;
  auto loss = [&] {
    const MatD& phi = net.forward(trunk, x);
    const double ce = softmax_cross_entropy<double>(net.forward(act, phi), actions, d_logits);
    const double nll = gaussian_nll<double>(net.forward(trans, phi, onehot), net.vector("log_std"),
                                            next, d_mean, d_log_std);
    return ce + lambda * nll;
  };
  loss();
  net.zero_grad();
  d_trunk = net.backward(act, d_logits);
  d_mean *= lambda;
  d_trunk += net.backward(trans, d_mean).leftCols(net.output_dim(trunk));
  net.vector_grad("log_std") += lambda * d_log_std;
  const MatD dx = net.backward(trunk, d_trunk);
  const Vector<double> grads = net.grads();
  expect_gradient(loss, net.params().data(), grads.data(), net.num_params(), "tril dθ");
  expect_gradient(loss, x.data(), dx.data(), x.size(), "tril dx");
}

TEST(NnNetworkTest, ForwardFromInputFollowsSources) {
  Architecture arch;
  arch.input_dim = 2;
  arch.parts.push_back({"trunk", "", 0, {{4, Activation::kTanh}}});
  arch.parts.push_back(mlp_part("head", {3}, 2, Activation::kRelu, 1.0, "trunk"));
  Network<double> net(arch, 1);
  Pcg64 rng(2);
  MatD x = random_weights(rng, 3, 2);
  const MatD chained = net.forward_from_input(1, x);
  MatD phi = net.forward(0, x);
  EXPECT_EQ(chained, net.forward(1, phi));
}

TEST(NnNetworkTest, ConstPredictMatchesForward) {
  TrilLike tril;
  const Network<float> net(tril.arch, 6);
  Network<float> cached = net;
  Pcg64 rng(3);
  RowMatrix<float> x = random_weights(rng, 5, 3).cast<float>();
  RowMatrix<float> onehot = RowMatrix<float>::Zero(5, 3);
  for (int b = 0; b < 5; ++b) onehot(b, b % 3) = 1;
  const RowMatrix<float>& phi = cached.forward(0, x);
  EXPECT_EQ(net.predict(0, x), phi);
  EXPECT_EQ(net.predict(1, x), cached.forward(1, phi));
  EXPECT_EQ(net.predict(2, x, onehot), cached.forward(2, phi, onehot));
  RowMatrix<float> one = x.topRows(1);
  EXPECT_EQ(net.predict(1, one), cached.forward(1, phi).topRows(1));
  EXPECT_THROW(net.predict(2, x), Error);
  EXPECT_THROW(net.predict(0, onehot.leftCols(2)), Error);
}

TEST(NnNetworkTest, SeededInitIsReproducibleAndFollowsItsScheme) {
  Architecture arch;
  arch.input_dim = 4;
  arch.parts.push_back({"a",
                        "",
                        0,
                        {{8, Activation::kTanh, Init::kNormc, 1.0},
                         {3, Activation::kIdentity, Init::kNormc, 0.01},
                         {5, Activation::kIdentity, Init::kGlorotUniform, 2.0}}});
  arch.vectors.push_back({"v", 3, -0.5});
  Network<float> a(arch, 42), b(arch, 42), c(arch, 43);
  Network<double> d(arch, 42);
  EXPECT_EQ(a.params(), b.params());
  EXPECT_NE(a.params(), c.params());
  EXPECT_LT((a.params().cast<double>() - d.params()).cwiseAbs().maxCoeff(), 1e-7);
  for (int o = 0; o < 8; ++o) EXPECT_NEAR(d.weight(0, 0).col(o).norm(), 1.0, 1e-12);
  for (int o = 0; o < 3; ++o) EXPECT_NEAR(d.weight(0, 1).col(o).norm(), 0.01, 1e-12);
  const double limit = 2.0 * std::sqrt(6.0 / (3 + 5));
  EXPECT_LE(d.weight(0, 2).cwiseAbs().maxCoeff(), limit);
  EXPECT_GT(d.weight(0, 2).cwiseAbs().maxCoeff(), 0.5 * limit);
  for (int l = 0; l < 3; ++l) EXPECT_EQ(d.bias(0, l).norm(), 0.0);
  EXPECT_EQ(d.vector("v"), Vector<double>::Constant(3, -0.5));
  // The flat buffer is exactly the layers followed by the vectors.
  EXPECT_EQ(d.num_params(), 4 * 8 + 8 + 8 * 3 + 3 + 3 * 5 + 5 + 3);
}

TEST(NnNetworkTest, CopiesAreIndependent) {
  Network<float> online(two_layer(Activation::kTanh, Activation::kIdentity), 9);
  Network<float> target = online;
  online.params().array() += 1.0f;
  EXPECT_NE(online.params(), target.params());
  RowMatrix<float> x = RowMatrix<float>::Ones(2, 3);
  EXPECT_NE(online.forward(0, x), target.forward(0, x));
}

TEST(NnNetworkTest, RejectsBadShapesAndNames) {
  TrilLike tril;
  Network<float> net(tril.arch, 1);
  RowMatrix<float> x3 = RowMatrix<float>::Zero(2, 3), x2 = RowMatrix<float>::Zero(2, 2);
  EXPECT_THROW(net.forward(0, x2), Error);
  EXPECT_THROW(net.part("nope"), Error);
  EXPECT_THROW(net.vector("nope"), Error);
  const RowMatrix<float>& phi = net.forward(0, x3);
  EXPECT_THROW(net.forward(2, phi), Error);  // needs the onehot extra input
  EXPECT_THROW(net.backward(0, x2), Error);
  Architecture bad = tril.arch;
  bad.parts[1].source = "later";
  EXPECT_THROW(Network<float>(bad, 1), Error);
  bad = tril.arch;
  bad.parts[2].name = "trunk";
  EXPECT_THROW(Network<float>(bad, 1), Error);
  bad = tril.arch;
  bad.parts[0].layers[0].out = 0;
  EXPECT_THROW(Network<float>(bad, 1), Error);
}

TEST(NnNetworkTest, FloatTrainingFitsASmoothFunction) {
  // y = sin(2x) on [-1, 1] with 2×32 tanh and Adam: the MSE must fall well below the variance.
  Architecture arch;
  arch.input_dim = 1;
  arch.parts.push_back(mlp_part("f", {32, 32}, 1, Activation::kTanh, 1.0));
  Network<float> net(arch, 3);
  AdamSettings settings;
  settings.lr = 1e-2;
  Adam<float> adam(settings, net.num_params());
  RowMatrix<float> x(64, 1), y(64, 1), d;
  for (int i = 0; i < 64; ++i) {
    x(i, 0) = -1.0f + 2.0f * i / 63.0f;
    y(i, 0) = std::sin(2.0f * x(i, 0));
  }
  double first = 0, last = 0;
  for (int step = 0; step < 400; ++step) {
    last = mse<float>(net.forward(0, x), y, d);
    if (step == 0) first = last;
    net.zero_grad();
    net.backward(0, d);
    adam.step(net.params(), net.grads());
  }
  EXPECT_GT(first, 0.1);
  EXPECT_LT(last, 2e-3);
}

#if defined(BATCHIRL_COUNT_MALLOCS)
TEST(NnNetworkTest, WarmTrainStepsDoNotAllocate) {
  // A DQN step (forward, Huber, backward, clip, Adam, Polyak) and a TRIL step (two heads, concat).
  Architecture q_arch;
  q_arch.input_dim = 4;
  q_arch.parts.push_back(mlp_part("q", {128, 128}, 3));
  Network<float> q(q_arch, 1), q_target(q_arch, 2);
  Network<float> tril(TrilLike().arch, 3);
  Adam<float> adam_q(AdamSettings{}, q.num_params()), adam_t(AdamSettings{}, tril.num_params());
  Pcg64 rng(8);
  const int batch = 64;
  RowMatrix<float> s = random_weights(rng, batch, 4).cast<float>();
  RowMatrix<float> s3 = random_weights(rng, batch, 3).cast<float>();
  RowMatrix<float> next = random_weights(rng, batch, 2).cast<float>();
  std::vector<int> actions(batch);
  for (int b = 0; b < batch; ++b) actions[b] = b % 3;
  Vector<float> targets = Vector<float>::Ones(batch), weights = Vector<float>::Ones(batch), td,
                d_log_std;
  RowMatrix<float> d_q, onehot, d_logits, d_mean, d_trunk;
  one_hot<float>(actions, 3, onehot);
  std::vector<int> greedy;
  auto steps = [&] {
    q.forward(0, s);
    huber_selected<float>(q.output(0), actions, targets, weights, d_q, td);
    q.zero_grad();
    q.backward(0, d_q);
    clip_grad_norm(q.grads(), 10.0);
    adam_q.step(q.params(), q.grads());
    polyak_update(q_target.params(), q.params(), 0.01);
    argmax_rows(q_target.forward(0, s), greedy);

    const RowMatrix<float>& phi = tril.forward(0, s3);
    softmax_cross_entropy<float>(tril.forward(1, phi), actions, d_logits);
    gaussian_nll<float>(tril.forward(2, phi, onehot), tril.vector("log_std"), next, d_mean,
                        d_log_std);
    tril.zero_grad();
    d_trunk = tril.backward(1, d_logits);
    d_trunk += tril.backward(2, d_mean).leftCols(4);
    tril.vector_grad("log_std") += d_log_std;
    tril.backward(0, d_trunk);
    adam_t.step(tril.params(), tril.grads());
  };
  steps();  // warm-up sizes every buffer
  g_mallocs = 0;
  g_count_mallocs = true;
  for (int i = 0; i < 3; ++i) steps();
  g_count_mallocs = false;
  EXPECT_EQ(g_mallocs.load(), 0);
}
#endif

}  // namespace
}  // namespace batchirl::nn
