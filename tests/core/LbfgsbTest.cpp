#include "lobe/optim/Lbfgsb.h"

#include "lobe/util/Error.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <vector>

namespace {

using lobe::optim::Lbfgsb;
using lobe::optim::LbfgsbOptions;
using lobe::optim::LbfgsbState;

constexpr double kInf = std::numeric_limits<double>::infinity();

// f(x) with its gradient written into g.
using Objective = std::function<double(const double* x, double* g)>;

// The reverse-communication loop every caller writes.
LbfgsbState solve(Lbfgsb& solver, const Objective& objective, const std::vector<double>& x0) {
  std::vector<double> g(std::size_t(solver.size()));
  LbfgsbState s = solver.start(x0.data());
  while (s == LbfgsbState::Evaluate) {
    const double f = objective(solver.x(), g.data());
    s = solver.answer(f, g.data());
  }
  return s;
}

// Extended Rosenbrock over y = x - shift: sum_i 100 (y_{i+1} - y_i^2)^2 + (1 - y_i)^2.
double rosenbrock(int n, const double* x, const double* shift, double* g) {
  double f = 0.0;
  for (int i = 0; i < n; ++i) g[i] = 0.0;
  for (int i = 0; i + 1 < n; ++i) {
    const double yi = x[i] - shift[i], yj = x[i + 1] - shift[i + 1];
    const double r = yj - yi * yi, s = 1.0 - yi;
    f += 100.0 * r * r + s * s;
    g[i] += -400.0 * yi * r - 2.0 * s;
    g[i + 1] += 200.0 * r;
  }
  return f;
}

Objective rosenbrock2d() {
  return [](const double* x, double* g) {
    const double zero[2] = {0.0, 0.0};
    return rosenbrock(2, x, zero, g);
  };
}

LbfgsbOptions tight() {
  LbfgsbOptions o;
  o.factr = 10.0;
  o.pgtol = 1e-10;
  return o;
}

TEST(LbfgsbTest, UnboundedRosenbrockReachesOneOne) {
  Lbfgsb solver(2, tight());
  ASSERT_EQ(solve(solver, rosenbrock2d(), {-1.2, 1.0}), LbfgsbState::Converged) << solver.message();
  EXPECT_NEAR(solver.x()[0], 1.0, 1e-5);
  EXPECT_NEAR(solver.x()[1], 1.0, 1e-5);
  EXPECT_LT(solver.f(), 1e-10);
  EXPECT_EQ(solver.message().rfind("CONVERGENCE", 0), 0u) << solver.message();
  EXPECT_GT(solver.iterations(), 10);  // Rosenbrock's valley takes real work.
  EXPECT_GE(solver.evaluations(), solver.iterations());
}

// For x1 <= 1/2, f >= (1 - x1)^2 >= 1/4, with equality only at x1 = 1/2, x2 = x1^2 = 1/4.
// KKT there: df/dx1 = -400 x1 (x2 - x1^2) - 2 (1 - x1) = -1 < 0 at an upper bound (descent
// would leave the box) and df/dx2 = 200 (x2 - x1^2) = 0 for the free x2.
TEST(LbfgsbTest, BoundedRosenbrockStopsOnTheActiveBound) {
  Lbfgsb solver(2, tight());
  const double lower[2] = {-2.0, -2.0}, upper[2] = {0.5, 2.0};
  solver.setBounds(lower, upper);
  ASSERT_EQ(solve(solver, rosenbrock2d(), {-1.2, 1.0}), LbfgsbState::Converged) << solver.message();
  EXPECT_EQ(solver.x()[0], 0.5);  // projected onto the bound exactly
  EXPECT_NEAR(solver.x()[1], 0.25, 1e-8);
  EXPECT_NEAR(solver.f(), 0.25, 1e-12);
  double g[2];
  rosenbrock2d()(solver.x(), g);
  EXPECT_NEAR(g[0], -1.0, 1e-6);
  EXPECT_LT(g[0], 0.0);
  EXPECT_NEAR(g[1], 0.0, 1e-8);
}

// f = 1/2 x^T A x - b^T x on mixed bounds, built backwards from a chosen KKT point: x* with
// some coordinates on bounds, gradient A x* - b = gStar with gStar_i = 0 on free coordinates,
// > 0 on active lower bounds and < 0 on active upper bounds. A is SPD, so x* is the unique
// minimiser, and strict complementarity makes the active set unambiguous.
TEST(LbfgsbTest, BoundedQuadraticFindsKnownActiveSet) {
  constexpr int n = 10;
  enum Role { Free, AtLower, AtUpper };
  struct Var {
    double lower, upper, xStar, gStar;
    Role role;
  };
  const Var vars[n] = {
      {-1.0, 1.0, -1.0, 0.7, AtLower},  {-1.0, 1.0, 0.3, 0.0, Free},
      {-kInf, 2.0, 2.0, -0.4, AtUpper}, {-kInf, kInf, -0.8, 0.0, Free},
      {0.0, kInf, 0.0, 1.1, AtLower},   {-1.0, 1.0, 1.0, -0.9, AtUpper},
      {-2.0, 3.0, 1.5, 0.0, Free},      {0.5, kInf, 2.25, 0.0, Free},
      {-1.0, 1.0, 1.0, -0.25, AtUpper}, {-kInf, 0.0, -0.6, 0.0, Free},
  };
  // A = M^T M + I with a deterministic dense M: SPD, moderately conditioned, fully coupled.
  double M[n][n], A[n][n];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M[i][j] = std::sin(7.0 * i + 3.0 * j + 1.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      A[i][j] = i == j ? 1.0 : 0.0;
      for (int k = 0; k < n; ++k) A[i][j] += M[k][i] * M[k][j];
    }
  double b[n], lower[n], upper[n];
  for (int i = 0; i < n; ++i) {
    double Ax = 0.0;
    for (int j = 0; j < n; ++j) Ax += A[i][j] * vars[j].xStar;
    b[i] = Ax - vars[i].gStar;
    lower[i] = vars[i].lower;
    upper[i] = vars[i].upper;
  }
  const Objective quadratic = [&](const double* x, double* g) {
    double f = 0.0;
    for (int i = 0; i < n; ++i) {
      double Ax = 0.0;
      for (int j = 0; j < n; ++j) Ax += A[i][j] * x[j];
      g[i] = Ax - b[i];
      f += 0.5 * x[i] * Ax - b[i] * x[i];
    }
    return f;
  };

  LbfgsbOptions options = tight();
  options.m = 10;
  Lbfgsb solver(n, options);
  solver.setBounds(lower, upper);
  ASSERT_EQ(solve(solver, quadratic, std::vector<double>(n, 0.1)), LbfgsbState::Converged)
      << solver.message();
  for (int i = 0; i < n; ++i) {
    const double xi = solver.x()[i];
    EXPECT_NEAR(xi, vars[i].xStar, 1e-6) << "variable " << i;
    switch (vars[i].role) {
      case AtLower:
        EXPECT_EQ(xi, vars[i].lower) << "variable " << i;
        break;
      case AtUpper:
        EXPECT_EQ(xi, vars[i].upper) << "variable " << i;
        break;
      case Free:
        EXPECT_TRUE(xi > vars[i].lower && xi < vars[i].upper) << "variable " << i;
        break;
    }
  }
}

// A family of bounded, shifted Rosenbrocks of dimension 4..10; some boxes cut the minimum.
struct Problem {
  std::vector<double> shift, lower, upper, x0;
};

Problem makeProblem(int p) {
  const int n = 4 + p % 7;
  Problem q;
  for (int i = 0; i < n; ++i) {
    q.shift.push_back(0.3 * std::sin(1.7 * p + 0.9 * i));
    q.lower.push_back(-2.0 + 0.1 * std::cos(p + i));
    q.upper.push_back((p + i) % 3 == 0 ? 0.8 + 0.2 * std::sin(p * i) : kInf);
    q.x0.push_back(-1.2 + 0.5 * std::cos(2.3 * p + 1.1 * i));
  }
  return q;
}

struct Outcome {
  LbfgsbState state = LbfgsbState::Failed;
  std::vector<double> x;
  double f = 0.0;
  int iterations = 0, evaluations = 0;
};

Outcome solveProblem(int p) {
  const Problem q = makeProblem(p);
  const int n = int(q.x0.size());
  Lbfgsb solver(n);
  solver.setBounds(q.lower.data(), q.upper.data());
  Outcome out;
  out.state = solve(
      solver, [&](const double* x, double* g) { return rosenbrock(n, x, q.shift.data(), g); },
      q.x0);
  out.x.assign(solver.x(), solver.x() + n);
  out.f = solver.f();
  out.iterations = solver.iterations();
  out.evaluations = solver.evaluations();
  return out;
}

TEST(LbfgsbTest, ParallelSolvesAreBitIdenticalToSerial) {
  constexpr int count = 200;
  std::vector<Outcome> serial(count), parallel(count);
  for (int p = 0; p < count; ++p) serial[p] = solveProblem(p);
  tbb::parallel_for(0, count, [&](int p) { parallel[p] = solveProblem(p); });

  int converged = 0;
  for (int p = 0; p < count; ++p) {
    const Outcome &s = serial[p], &t = parallel[p];
    converged += s.state == LbfgsbState::Converged;
    ASSERT_EQ(s.state, t.state) << "problem " << p;
    ASSERT_EQ(s.iterations, t.iterations) << "problem " << p;
    ASSERT_EQ(s.evaluations, t.evaluations) << "problem " << p;
    ASSERT_EQ(s.x.size(), t.x.size());
    EXPECT_EQ(std::memcmp(s.x.data(), t.x.data(), s.x.size() * sizeof(double)), 0)
        << "problem " << p;
    EXPECT_EQ(std::memcmp(&s.f, &t.f, sizeof(double)), 0) << "problem " << p;
  }
  // Identical garbage would also compare equal: most of these must actually solve.
  EXPECT_GE(converged, count * 9 / 10);
}

TEST(LbfgsbTest, IterationCapIsHonoured) {
  LbfgsbOptions options;
  options.maxIterations = 3;
  Lbfgsb solver(2, options);
  const std::vector<double> x0 = {-1.2, 1.0};
  ASSERT_EQ(solve(solver, rosenbrock2d(), x0), LbfgsbState::IterationLimit) << solver.message();
  EXPECT_EQ(solver.iterations(), 3);
  double g[2];
  const double f0 = rosenbrock2d()(x0.data(), g);
  // x() is the third iterate itself, with its own f, and it made progress.
  EXPECT_EQ(solver.f(), rosenbrock2d()(solver.x(), g));
  EXPECT_LT(solver.f(), f0);
  EXPECT_LE(solver.bestF(), solver.f());
}

// The library tests convergence only when re-entered after NEW_X; a solve whose last allowed
// iteration converges must still say Converged, not IterationLimit.
TEST(LbfgsbTest, ConvergenceOnTheLastAllowedIterationIsConverged) {
  Lbfgsb unlimited(2);
  ASSERT_EQ(solve(unlimited, rosenbrock2d(), {-1.2, 1.0}), LbfgsbState::Converged);
  LbfgsbOptions options;
  options.maxIterations = unlimited.iterations();
  Lbfgsb capped(2, options);
  ASSERT_EQ(solve(capped, rosenbrock2d(), {-1.2, 1.0}), LbfgsbState::Converged) << capped.message();
  EXPECT_EQ(capped.iterations(), unlimited.iterations());
  EXPECT_EQ(capped.f(), unlimited.f());
  options.maxIterations = unlimited.iterations() - 1;
  Lbfgsb shorter(2, options);
  EXPECT_EQ(solve(shorter, rosenbrock2d(), {-1.2, 1.0}), LbfgsbState::IterationLimit);
}

TEST(LbfgsbTest, EvaluationCapIsHonoured) {
  LbfgsbOptions options;
  options.maxEvaluations = 7;
  Lbfgsb solver(2, options);
  ASSERT_EQ(solve(solver, rosenbrock2d(), {-1.2, 1.0}), LbfgsbState::EvaluationLimit)
      << solver.message();
  EXPECT_EQ(solver.evaluations(), 7);
  double g[2];
  EXPECT_EQ(solver.f(), rosenbrock2d()(solver.x(), g));
  EXPECT_EQ(solver.f(), solver.bestF());
}

// The gradient handed back is -100 times the true one, so the first search direction climbs.
// The backtracking then only shrinks the step about twofold per trial (f rises slowly relative
// to the claimed slope), and after 20 backtracks in the first iteration the library gives up
// with ABNORMAL_TERMINATION_IN_LNSRCH and restores x0. (With the negated gradient unscaled the
// steps shrink tenfold, hit rounding first, and 3.0 then reports "CONVERGENCE:
// REL_REDUCTION_OF_F" at x0: a line-search WARNING counts as success.)
TEST(LbfgsbTest, InconsistentGradientEndsAbnormallyWithoutCrashing) {
  const Objective liar = [](const double* x, double* g) {
    g[0] = -100.0 * 2.0 * (x[0] - 1.0);
    g[1] = -100.0 * 8.0 * (x[1] + 0.5);
    return (x[0] - 1.0) * (x[0] - 1.0) + 4.0 * (x[1] + 0.5) * (x[1] + 0.5);
  };
  const std::vector<double> x0 = {3.0, 2.0};
  double g[2];
  const double f0 = liar(x0.data(), g);
  Lbfgsb solver(2);
  const LbfgsbState s = solve(solver, liar, x0);
  ASSERT_EQ(s, LbfgsbState::Abnormal) << solver.message();
  EXPECT_EQ(solver.message(), "ABNORMAL_TERMINATION_IN_LNSRCH");
  EXPECT_LE(solver.bestF(), f0);
  EXPECT_EQ(solver.x()[0], x0[0]);  // the iterate before the failed line search
  EXPECT_EQ(solver.x()[1], x0[1]);
  EXPECT_EQ(solver.f(), f0);
  EXPECT_GT(solver.evaluations(), 20);
}

TEST(LbfgsbTest, NonFiniteAnswerEndsAbnormallyAtTheBestPoint) {
  // Finite at x0 = (-1.2, 1); NaN above x2 = 1.2, where the first trial point (a unit step
  // along -g / |g| = (0.93, 0.38)) lands.
  const Objective cliff = [](const double* x, double* g) {
    const double zero[2] = {0.0, 0.0};
    const double f = rosenbrock(2, x, zero, g);
    return x[1] <= 1.2 ? f : std::nan("");
  };
  const std::vector<double> x0 = {-1.2, 1.0};
  Lbfgsb solver(2);
  ASSERT_EQ(solve(solver, cliff, x0), LbfgsbState::Abnormal);
  EXPECT_EQ(solver.message(), "ABNORMAL: NON-FINITE F OR G FROM CALLER");
  EXPECT_TRUE(std::isfinite(solver.bestF()));
  EXPECT_EQ(solver.f(), solver.bestF());
  EXPECT_EQ(solver.x()[0], solver.bestX()[0]);
  EXPECT_EQ(solver.x()[1], solver.bestX()[1]);
  double g[2];
  EXPECT_EQ(solver.bestF(), cliff(solver.bestX(), g));
}

TEST(LbfgsbTest, InfeasibleBoundsFail) {
  Lbfgsb solver(2);
  const double lower[2] = {0.0, 1.0}, upper[2] = {1.0, 0.0};  // x2 in [1, 0]
  solver.setBounds(lower, upper);
  const double x0[2] = {0.5, 0.5};
  EXPECT_EQ(solver.start(x0), LbfgsbState::Failed);
  EXPECT_EQ(solver.message().rfind("ERROR", 0), 0u) << solver.message();
  EXPECT_EQ(solver.evaluations(), 0);
}

TEST(LbfgsbTest, BadOptionsAreRejected) {
  LbfgsbOptions options;
  options.m = 0;
  EXPECT_THROW(Lbfgsb(2, options), lobe::InputError);
  options = {};
  options.pgtol = -1.0;
  EXPECT_THROW(Lbfgsb(2, options), lobe::InputError);
}

// Our no-op timer_ (Lbfgsb.cpp) must replace the library's cpu_time-calling one; if linking
// ever stops interposing it, the count stays at zero.
TEST(LbfgsbTest, TimerIsInterposed) {
  const std::uint64_t before = lobe::optim::lbfgsbTimerCallsOnThisThread();
  Lbfgsb solver(2);
  ASSERT_EQ(solve(solver, rosenbrock2d(), {-1.2, 1.0}), LbfgsbState::Converged);
  EXPECT_GT(lobe::optim::lbfgsbTimerCallsOnThisThread(), before);
}

}  // namespace
