#include "batchirl/irl/min_norm_point.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <vector>

#include "batchirl/core/error.h"
#include "batchirl/core/rng.h"

namespace batchirl::irl {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

VectorXd vec(std::initializer_list<double> v) {
  VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

MatrixXd cols(std::initializer_list<VectorXd> v) {
  MatrixXd out(v.begin()->size(), static_cast<Eigen::Index>(v.size()));
  Eigen::Index j = 0;
  for (const VectorXd& c : v) out.col(j++) = c;
  return out;
}

// Every property the optimum must have: lambda on the simplex, mu_bar = sum lambda mu,
// margin = |mu_E - mu_bar| = min_j w'(mu_E - mu_j) (duality), and the KKT certificate
// x'(mu_E - mu_j) >= |x|^2 for every j, which makes x the minimum-norm point.
void expect_optimal(const VectorXd& mu_e, const MatrixXd& mus, const MaxMarginResult& r,
                    double tol = 1e-9) {
  ASSERT_EQ(r.mixture.size(), mus.cols());
  EXPECT_GE(r.mixture.minCoeff(), 0.0);
  EXPECT_NEAR(r.mixture.sum(), 1.0, 1e-12);
  EXPECT_LE((r.mu_bar - mus * r.mixture).norm(), 1e-12 * (1.0 + mus.norm()));
  const VectorXd x = mu_e - r.mu_bar;
  EXPECT_NEAR(r.margin, x.norm(), tol * (1.0 + x.norm()));
  const MatrixXd diffs = (-mus).colwise() + mu_e;
  const double scale = diffs.colwise().squaredNorm().maxCoeff();
  EXPECT_GE((diffs.transpose() * x).minCoeff(), x.squaredNorm() - tol * scale);
  if (r.margin > 0.0) {
    EXPECT_NEAR(r.w.norm(), 1.0, 1e-12);
    EXPECT_NEAR((diffs.transpose() * r.w).minCoeff(), r.margin, tol * (1.0 + std::sqrt(scale)));
  } else {
    EXPECT_EQ(r.w.norm(), 0.0);
  }
}

// Exact reference by enumeration: the minimum-norm point is the affine minimiser of some subset
// with non-negative weights; try every subset (KKT system on the Gram matrix, LU) and keep the
// best.
double brute_force_margin(const VectorXd& mu_e, const MatrixXd& mus, VectorXd* best_lambda) {
  const MatrixXd p = (-mus).colwise() + mu_e;
  const int m = static_cast<int>(p.cols());
  double best = std::numeric_limits<double>::infinity();
  for (int mask = 1; mask < (1 << m); ++mask) {
    std::vector<int> s;
    for (int j = 0; j < m; ++j)
      if (mask & (1 << j)) s.push_back(j);
    const int k = static_cast<int>(s.size());
    MatrixXd kkt = MatrixXd::Zero(k + 1, k + 1);
    for (int a = 0; a < k; ++a) {
      for (int b = 0; b < k; ++b) kkt(a, b) = p.col(s[a]).dot(p.col(s[b]));
      kkt(a, k) = kkt(k, a) = 1.0;
    }
    Eigen::FullPivLU<MatrixXd> lu(kkt);
    if (!lu.isInvertible()) continue;
    VectorXd rhs = VectorXd::Zero(k + 1);
    rhs[k] = 1.0;
    VectorXd sol = lu.solve(rhs);
    if (sol.head(k).minCoeff() < -1e-12) continue;
    VectorXd lam = VectorXd::Zero(m);
    for (int a = 0; a < k; ++a) lam[s[a]] = sol[a];
    double n = (p * lam).norm();
    if (n < best) {
      best = n;
      *best_lambda = lam;
    }
  }
  return best;
}

// Euclidean projection onto the probability simplex (sort-based).
VectorXd project_simplex(VectorXd v) {
  VectorXd u = v;
  std::sort(u.data(), u.data() + u.size(), std::greater<double>());
  double css = 0.0, theta = 0.0;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    css += u[i];
    double t = (css - 1.0) / static_cast<double>(i + 1);
    if (u[i] - t > 0.0) theta = t;
  }
  return (v.array() - theta).max(0.0).matrix();
}

// Accelerated projected gradient (FISTA) on min |P lambda|^2 / 2 over the simplex.
double pgd_margin(const VectorXd& mu_e, const MatrixXd& mus) {
  const MatrixXd p = (-mus).colwise() + mu_e;
  const MatrixXd g = p.transpose() * p;
  const double lip = Eigen::SelfAdjointEigenSolver<MatrixXd>(g).eigenvalues().maxCoeff() + 1e-300;
  const Eigen::Index m = p.cols();
  VectorXd lam = VectorXd::Constant(m, 1.0 / static_cast<double>(m)), y = lam;
  double t = 1.0;
  for (int it = 0; it < 20000; ++it) {
    VectorXd next = project_simplex(y - (g * y) / lip);
    double tn = (1.0 + std::sqrt(1.0 + 4.0 * t * t)) / 2.0;
    y = next + ((t - 1.0) / tn) * (next - lam);
    lam = next;
    t = tn;
  }
  return (p * lam).norm();
}

TEST(MaxMargin, OnePoint) {
  MaxMarginResult r = max_margin(vec({3, 4}), cols({vec({0, 0})}));
  EXPECT_DOUBLE_EQ(r.margin, 5.0);
  EXPECT_TRUE(r.w.isApprox(vec({0.6, 0.8})));
  EXPECT_EQ(r.mixture, vec({1.0}));
  EXPECT_EQ(r.mu_bar, vec({0, 0}));
}

TEST(MaxMargin, SegmentInteriorAndEndpoint) {
  MatrixXd seg = cols({vec({0, 0}), vec({2, 0})});
  MaxMarginResult in = max_margin(vec({1, 1}), seg);
  EXPECT_NEAR(in.margin, 1.0, 1e-14);
  EXPECT_LE((in.mixture - vec({0.5, 0.5})).norm(), 1e-14);
  EXPECT_LE((in.mu_bar - vec({1, 0})).norm(), 1e-14);
  EXPECT_LE((in.w - vec({0, 1})).norm(), 1e-14);
  expect_optimal(vec({1, 1}), seg, in);

  MaxMarginResult end = max_margin(vec({3, 1}), seg);
  EXPECT_NEAR(end.margin, std::sqrt(2.0), 1e-14);
  EXPECT_LE((end.mixture - vec({0, 1})).norm(), 1e-14);
  expect_optimal(vec({3, 1}), seg, end);
}

TEST(MaxMargin, Triangle2D) {
  MatrixXd tri = cols({vec({0, 0}), vec({4, 0}), vec({0, 4})});
  MaxMarginResult edge = max_margin(vec({3, 3}), tri);
  EXPECT_NEAR(edge.margin, std::sqrt(2.0), 1e-13);
  EXPECT_LE((edge.mixture - vec({0, 0.5, 0.5})).norm(), 1e-13);
  expect_optimal(vec({3, 3}), tri, edge);

  MaxMarginResult vertex = max_margin(vec({-1, -1}), tri);
  EXPECT_NEAR(vertex.margin, std::sqrt(2.0), 1e-13);
  EXPECT_LE((vertex.mixture - vec({1, 0, 0})).norm(), 1e-13);
  expect_optimal(vec({-1, -1}), tri, vertex);

  MaxMarginResult inside = max_margin(vec({1, 1}), tri);
  EXPECT_EQ(inside.margin, 0.0);
  EXPECT_EQ(inside.w, VectorXd::Zero(2));
  EXPECT_LE((inside.mixture - vec({0.5, 0.25, 0.25})).norm(), 1e-12);
  EXPECT_LE((inside.mu_bar - vec({1, 1})).norm(), 1e-12);
  expect_optimal(vec({1, 1}), tri, inside);
}

TEST(MaxMargin, Triangle3DFaceEdgeVertex) {
  MatrixXd tri = cols({vec({1, 0, 0}), vec({0, 1, 0}), vec({0, 0, 1})});
  MaxMarginResult face = max_margin(vec({1, 1, 1}), tri);
  EXPECT_NEAR(face.margin, 2.0 / std::sqrt(3.0), 1e-13);
  EXPECT_LE((face.mixture - VectorXd::Constant(3, 1.0 / 3.0)).norm(), 1e-13);
  EXPECT_LE((face.w - VectorXd::Constant(3, 1.0 / std::sqrt(3.0))).norm(), 1e-13);
  expect_optimal(vec({1, 1, 1}), tri, face);

  MaxMarginResult edge = max_margin(vec({1, 1, -1}), tri);
  EXPECT_NEAR(edge.margin, std::sqrt(1.5), 1e-13);
  EXPECT_LE((edge.mu_bar - vec({0.5, 0.5, 0})).norm(), 1e-13);
  expect_optimal(vec({1, 1, -1}), tri, edge);

  MaxMarginResult vertex = max_margin(vec({3, -1, -1}), tri);
  EXPECT_NEAR(vertex.margin, std::sqrt(6.0), 1e-13);
  EXPECT_LE((vertex.mixture - vec({1, 0, 0})).norm(), 1e-13);
  expect_optimal(vec({3, -1, -1}), tri, vertex);

  // mu_E in the face itself: margin 0.
  MaxMarginResult on = max_margin(vec({0.2, 0.3, 0.5}), tri);
  EXPECT_EQ(on.margin, 0.0);
  EXPECT_LE((on.mixture - vec({0.2, 0.3, 0.5})).norm(), 1e-12);
}

TEST(MaxMargin, DuplicatedAndCollinearPoints) {
  MatrixXd line =
      cols({vec({0, 0}), vec({1, 0}), vec({2, 0}), vec({2, 0}), vec({3, 0}), vec({1, 0})});
  MaxMarginResult r = max_margin(vec({1.5, 2}), line);
  EXPECT_NEAR(r.margin, 2.0, 1e-13);
  EXPECT_LE((r.mu_bar - vec({1.5, 0})).norm(), 1e-13);
  expect_optimal(vec({1.5, 2}), line, r);

  MaxMarginResult beyond = max_margin(vec({5, 0}), line);
  EXPECT_NEAR(beyond.margin, 2.0, 1e-13);
  EXPECT_LE((beyond.mu_bar - vec({3, 0})).norm(), 1e-13);
  expect_optimal(vec({5, 0}), line, beyond);

  MaxMarginResult on_line = max_margin(vec({0.7, 0}), line);
  EXPECT_EQ(on_line.margin, 0.0);
  expect_optimal(vec({0.7, 0}), line, on_line);

  MatrixXd same = cols({vec({1, 1}), vec({1, 1}), vec({1, 1})});
  MaxMarginResult s = max_margin(vec({1, 1}), same);
  EXPECT_EQ(s.margin, 0.0);
  EXPECT_NEAR(s.mixture.sum(), 1.0, 1e-15);
  MaxMarginResult s2 = max_margin(vec({4, 5}), same);
  EXPECT_NEAR(s2.margin, 5.0, 1e-14);
  expect_optimal(vec({4, 5}), same, s2);

  // Collinear points in 3-D with a square of duplicates: a degenerate hull in a higher space.
  MatrixXd deg = cols({vec({0, 0, 0}), vec({1, 1, 0}), vec({2, 2, 0}), vec({0, 2, 0}),
                       vec({0, 2, 0}), vec({2, 0, 0}), vec({1, 1, 0})});
  MaxMarginResult d = max_margin(vec({1.5, 0.5, 3}), deg);
  EXPECT_NEAR(d.margin, 3.0, 1e-13);
  EXPECT_LE((d.mu_bar - vec({1.5, 0.5, 0})).norm(), 1e-13);
  expect_optimal(vec({1.5, 0.5, 3}), deg, d);
}

TEST(MaxMargin, RandomHighDimensionalAgainstSubsetEnumeration) {
  Pcg64 rng(123);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index d = 66;
    const Eigen::Index m = 1 + static_cast<Eigen::Index>(rng.below(11));
    MatrixXd mus(d, m);
    for (Eigen::Index j = 0; j < m; ++j)
      for (Eigen::Index i = 0; i < d; ++i) mus(i, j) = rng.normal();
    VectorXd mu_e(d);
    // Mostly near the hull so the optimum sits on faces of every size, sometimes far away.
    VectorXd centre = mus.rowwise().mean();
    for (Eigen::Index i = 0; i < d; ++i)
      mu_e[i] = centre[i] + (trial % 4 == 0 ? 3.0 : 0.3) * rng.normal();
    MaxMarginResult r = max_margin(mu_e, mus);
    VectorXd lam_ref;
    double ref = brute_force_margin(mu_e, mus, &lam_ref);
    EXPECT_NEAR(r.margin, ref, 1e-10 * (1.0 + ref)) << "trial " << trial << " m=" << m;
    EXPECT_LE((r.mixture - lam_ref).norm(), 1e-8) << "trial " << trial;
    expect_optimal(mu_e, mus, r);
  }
}

TEST(MaxMargin, RandomLowDimensionalAgainstProjectedGradient) {
  // 11 points in 2-D or 3-D: affinely dependent sets, mu_E often inside the hull.
  Pcg64 rng(77);
  int inside = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Index d = 2 + trial % 2;
    const Eigen::Index m = 11;
    MatrixXd mus(d, m);
    for (Eigen::Index j = 0; j < m; ++j)
      for (Eigen::Index i = 0; i < d; ++i) mus(i, j) = rng.normal();
    if (trial % 5 == 0) mus.col(3) = mus.col(7);  // an exact duplicate
    VectorXd mu_e(d);
    for (Eigen::Index i = 0; i < d; ++i) mu_e[i] = 1.5 * rng.normal();
    MaxMarginResult r = max_margin(mu_e, mus);
    double ref = pgd_margin(mu_e, mus);
    EXPECT_NEAR(r.margin, ref, 1e-6) << "trial " << trial;
    EXPECT_LE(r.margin, ref + 1e-12);  // Wolfe is exact; the iterative reference can only be worse
    expect_optimal(mu_e, mus, r);
    if (r.margin == 0.0) ++inside;
  }
  EXPECT_GT(inside, 3);  // the inside case was exercised
}

TEST(MaxMargin, NearlyDegenerateAndManyPoints) {
  // Points a hair off a line (1e-9 noise), and 200 points in 5-D: the corral must stay
  // well-posed under rounding and the result must still carry the optimality certificate.
  Pcg64 rng(99);
  for (int trial = 0; trial < 10; ++trial) {
    MatrixXd mus(3, 40);
    for (Eigen::Index j = 0; j < 40; ++j) {
      double s = rng.uniform(-1.0, 1.0);
      mus.col(j) = vec({s, 2.0 * s, -s}) + 1e-9 * vec({rng.normal(), rng.normal(), rng.normal()});
    }
    VectorXd mu_e = vec({rng.normal(), rng.normal(), rng.normal()});
    MaxMarginResult r = max_margin(mu_e, mus);
    expect_optimal(mu_e, mus, r, 1e-8);
    EXPECT_NEAR(r.margin, pgd_margin(mu_e, mus), 1e-6);
  }
  for (int trial = 0; trial < 5; ++trial) {
    MatrixXd mus(5, 200);
    for (Eigen::Index j = 0; j < 200; ++j)
      for (Eigen::Index i = 0; i < 5; ++i) mus(i, j) = rng.normal();
    VectorXd mu_e(5);
    for (Eigen::Index i = 0; i < 5; ++i) mu_e[i] = 2.5 * rng.normal();
    MaxMarginResult r = max_margin(mu_e, mus);
    expect_optimal(mu_e, mus, r);
    EXPECT_LE((r.mixture.array() > 0.0).count(), 6);  // Caratheodory: at most d + 1 points used
  }
}

TEST(MaxMargin, InsideHullRandomMixtures) {
  Pcg64 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Index d = 66, m = 11;
    MatrixXd mus(d, m);
    for (Eigen::Index j = 0; j < m; ++j)
      for (Eigen::Index i = 0; i < d; ++i) mus(i, j) = rng.normal();
    VectorXd lam(m);
    for (Eigen::Index j = 0; j < m; ++j) lam[j] = rng.uniform();
    lam /= lam.sum();
    MaxMarginResult r = max_margin(mus * lam, mus);
    EXPECT_EQ(r.margin, 0.0);
    // 11 points in 66-D are affinely independent, so the mixture is unique.
    EXPECT_LE((r.mixture - lam).norm(), 1e-8);
  }
}

TEST(MaxMargin, ScaleAndTranslationInvariant) {
  MatrixXd tri = cols({vec({0, 0}), vec({4, 0}), vec({0, 4})});
  MaxMarginResult a = max_margin(vec({3, 3}), tri);
  MaxMarginResult big = max_margin(vec({3e6, 3e6}), 1e6 * tri);
  EXPECT_NEAR(big.margin, 1e6 * a.margin, 1e-6);
  EXPECT_LE((big.mixture - a.mixture).norm(), 1e-12);
  MatrixXd shifted = tri.colwise() + vec({100, -50});
  MaxMarginResult s = max_margin(vec({103, -47}), shifted);
  EXPECT_NEAR(s.margin, a.margin, 1e-12);
}

TEST(MaxMargin, VectorOverloadAndMinNormPoint) {
  std::vector<VectorXd> mus = {vec({0, 0}), vec({2, 0})};
  MaxMarginResult r = max_margin(vec({1, 1}), mus);
  EXPECT_NEAR(r.margin, 1.0, 1e-14);
  MinNormPoint p = min_norm_point(cols({vec({-1, 1}), vec({1, 1}), vec({0, 3})}));
  EXPECT_LE((p.point - vec({0, 1})).norm(), 1e-14);
  EXPECT_LE((p.lambda - vec({0.5, 0.5, 0})).norm(), 1e-14);
}

TEST(MaxMargin, BadInputsThrow) {
  EXPECT_THROW(max_margin(vec({1, 2}), MatrixXd(2, 0)), Error);
  EXPECT_THROW(max_margin(vec({1, 2}), std::vector<VectorXd>{}), Error);
  EXPECT_THROW(max_margin(vec({1, 2}), cols({vec({1, 2, 3})})), Error);
  EXPECT_THROW(max_margin(vec({1, 2}), std::vector<VectorXd>{vec({1, 2}), vec({1})}), Error);
  EXPECT_THROW(max_margin(VectorXd(0), MatrixXd(0, 1)), Error);
  EXPECT_THROW(max_margin(vec({1, std::nan("")}), cols({vec({1, 2})})), Error);
  EXPECT_THROW(max_margin(vec({1, 2}),
                          cols({vec({1, 2}), vec({std::numeric_limits<double>::infinity(), 0})})),
               Error);
  MinNormPointSettings bad;
  bad.max_iterations = 0;
  EXPECT_THROW(max_margin(vec({1, 2}), cols({vec({1, 2})}), bad), Error);
  bad = {};
  bad.tolerance = std::nan("");
  EXPECT_THROW(min_norm_point(cols({vec({1, 2})}), bad), Error);
  try {
    max_margin(vec({1, 2}), cols({vec({1, 2}), vec({std::nan(""), 0})}));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mu_1"), std::string::npos) << e.what();
  }
}

TEST(ProjectionMaxMargin, FirstPointThenLineProjection) {
  ProjectionMaxMargin p(vec({2, 2}));
  EXPECT_THROW(p.mu_bar(), Error);
  p.add(vec({1, 1}));
  EXPECT_EQ(p.mu_bar(), vec({1, 1}));
  EXPECT_DOUBLE_EQ(p.t(), std::sqrt(2.0));
  p.add(vec({3, 1}));
  // a = (2, 0), b = (1, 1): c = 1/2 and mu_bar = (2, 1). The authors' parenthesis,
  // (mu_bar + c) * a elementwise, would give (3, 0).
  EXPECT_DOUBLE_EQ(p.last_step(), 0.5);
  EXPECT_LE((p.mu_bar() - vec({2, 1})).norm(), 1e-15);
  EXPECT_GT((p.mu_bar() - vec({3, 0})).norm(), 1.0);
  EXPECT_LE((p.w() - vec({0, 1})).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(p.t(), 1.0);
  EXPECT_LE((p.mixture() - vec({0.5, 0.5})).norm(), 1e-15);
  EXPECT_EQ(p.size(), 2u);
}

TEST(ProjectionMaxMargin, LineVersusSegment) {
  ProjectionMaxMargin line(vec({3, 1}));
  line.add(vec({0, 0}));
  line.add(vec({1, 0}));
  EXPECT_DOUBLE_EQ(line.last_step(), 3.0);  // Abbeel & Ng's step leaves the segment
  EXPECT_LE((line.mu_bar() - vec({3, 0})).norm(), 1e-15);
  EXPECT_LE((line.mixture() - vec({-2, 3})).norm(), 1e-15);

  ProjectionMaxMargin seg(vec({3, 1}), ProjectionSettings{.clamp_to_segment = true});
  seg.add(vec({0, 0}));
  seg.add(vec({1, 0}));
  EXPECT_DOUBLE_EQ(seg.last_step(), 1.0);
  EXPECT_LE((seg.mu_bar() - vec({1, 0})).norm(), 1e-15);
  EXPECT_LE((seg.mixture() - vec({0, 1})).norm(), 1e-15);
  seg.add(vec({1, 0}));  // repeats mu_bar: no direction, weight 0
  EXPECT_EQ(seg.last_step(), 0.0);
  EXPECT_LE((seg.mu_bar() - vec({1, 0})).norm(), 1e-15);
}

TEST(ProjectionMaxMargin, RandomInvariants) {
  Pcg64 rng(31);
  for (bool clamp : {false, true}) {
    const Eigen::Index d = 20;
    VectorXd mu_e(d);
    for (Eigen::Index i = 0; i < d; ++i) mu_e[i] = rng.normal();
    ProjectionMaxMargin p(mu_e, ProjectionSettings{.clamp_to_segment = clamp});
    std::vector<VectorXd> mus;
    double prev_t = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 11; ++k) {
      VectorXd mu(d);
      for (Eigen::Index i = 0; i < d; ++i) mu[i] = rng.normal();
      VectorXd before = k ? p.mu_bar() : mu;
      p.add(mu);
      mus.push_back(mu);
      MatrixXd m(d, k + 1);
      for (int j = 0; j <= k; ++j) m.col(j) = mus[j];
      EXPECT_LE((m * p.mixture() - p.mu_bar()).norm(), 1e-12);
      EXPECT_NEAR(p.mixture().sum(), 1.0, 1e-12);
      EXPECT_LE(p.t(), prev_t + 1e-12);  // projecting onto a set holding mu_bar never moves away
      if (k > 0 && !clamp) {
        EXPECT_NEAR(p.w().dot(mu - before), 0.0, 1e-10);  // orthogonal residual
      }
      if (clamp) {
        EXPECT_GE(p.mixture().minCoeff(), 0.0);
      }
      prev_t = p.t();
    }
    // Never closer than the exact projection onto the hull (when the mixture is convex).
    MatrixXd m(d, 11);
    for (int j = 0; j < 11; ++j) m.col(j) = mus[j];
    if (clamp) {
      EXPECT_GE(p.t(), max_margin(mu_e, m).margin - 1e-12);
    }
  }
}

TEST(ProjectionMaxMargin, BadInputsThrow) {
  EXPECT_THROW(ProjectionMaxMargin(VectorXd(0)), Error);
  EXPECT_THROW(ProjectionMaxMargin(vec({std::nan("")})), Error);
  ProjectionMaxMargin p(vec({1, 2}));
  EXPECT_THROW(p.add(vec({1})), Error);
  EXPECT_THROW(p.add(vec({1, std::nan("")})), Error);
  EXPECT_THROW(p.mixture(), Error);
  EXPECT_THROW(p.t(), Error);
}

}  // namespace
}  // namespace batchirl::irl
