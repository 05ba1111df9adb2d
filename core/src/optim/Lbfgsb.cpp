#include "lobe/optim/Lbfgsb.h"

#include "lobe/util/Error.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>

namespace {

// Per-thread so that counting costs no shared cache line: the point of the interposition
// below is that concurrent solves never touch shared state.
thread_local std::uint64_t timerCalls = 0;

}  // namespace

// The library's timer_ (timer.f) calls gfortran's cpu_time every iteration, a syscall
// (getrusage/clock_gettime on the process CPU clock) that was measured to serialise threads
// running many small solves. liblbfgsb.so exports timer_ and calls it through the PLT, so this
// definition, linked into our executables, interposes it; with the static liblbfgsb.a the
// archive's timer.o is simply never pulled in. The times it feeds only go to iprint >= 0
// output, which we never enable. LbfgsbTest.TimerIsInterposed checks this stays true.
extern "C" void timer_(double* ttime) {
  ++timerCalls;
  *ttime = 0.0;
}

namespace lobe::optim {

std::uint64_t lbfgsbTimerCallsOnThisThread() {
  return timerCalls;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The L-BFGS-B 3.0 nbd codes.
constexpr int kUnbounded = 0, kLowerOnly = 1, kBoth = 2, kUpperOnly = 3;

void validate(const LbfgsbOptions& o) {
  if (o.m < 1) throw InputError("L-BFGS-B: m (limited-memory corrections) must be >= 1");
  if (!(o.factr >= 0.0)) throw InputError("L-BFGS-B: factr must be >= 0");
  if (!(o.pgtol >= 0.0)) throw InputError("L-BFGS-B: pgtol must be >= 0");
  if (o.maxIterations < 1) throw InputError("L-BFGS-B: maxIterations must be >= 1");
  if (o.maxEvaluations < 1) throw InputError("L-BFGS-B: maxEvaluations must be >= 1");
}

std::string trimmed(const char* s, std::size_t length) {
  std::size_t end = length;
  while (end > 0 && (s[end - 1] == ' ' || s[end - 1] == '\0')) --end;
  return std::string(s, end);
}

// Fortran CHARACTER assignment: copy and pad with blanks.
void setFortranString(char* dst, std::size_t length, const char* src) {
  const std::size_t k = std::min(length, std::strlen(src));
  std::memcpy(dst, src, k);
  std::memset(dst + k, ' ', length - k);
}

}  // namespace

Lbfgsb::Lbfgsb(int n, LbfgsbOptions options) : n_(n), options_(options) {
  assert(n >= 1);
  validate(options_);
  const std::size_t nn = std::size_t(n), m = std::size_t(options_.m);
  x_.assign(nn, 0.0);
  g_.assign(nn, 0.0);
  bestX_.assign(nn, 0.0);
  lower_.assign(nn, 0.0);
  upper_.assign(nn, 0.0);
  nbd_.assign(nn, kUnbounded);
  // Work-array sizes from the setulb documentation of L-BFGS-B 3.0.
  wa_.assign(2 * m * nn + 5 * nn + 11 * m * m + 8 * m, 0.0);
  iwa_.assign(3 * nn, 0);
  isave_.assign(44, 0);
  dsave_.assign(29, 0.0);
  lsave_.assign(4, 0);
  setFortranString(task_, kTaskLength, "");
  setFortranString(csave_, kTaskLength, "");
}

void Lbfgsb::setBounds(const double* lower, const double* upper) {
  assert(state_ != LbfgsbState::Evaluate);
  for (int i = 0; i < n_; ++i) {
    const double l = lower ? lower[i] : -kInf;
    const double u = upper ? upper[i] : kInf;
    assert(!std::isnan(l) && !std::isnan(u));
    const bool hasLower = std::isfinite(l), hasUpper = std::isfinite(u);
    nbd_[i] = hasLower ? (hasUpper ? kBoth : kLowerOnly) : (hasUpper ? kUpperOnly : kUnbounded);
    lower_[i] = hasLower ? l : 0.0;
    upper_[i] = hasUpper ? u : 0.0;
  }
}

LbfgsbState Lbfgsb::start(const double* x0) {
  assert(x0 != nullptr);
  for (int i = 0; i < n_; ++i) {
    // max then min rather than std::clamp: lower > upper must reach the library's own check
    // (ERROR: NO FEASIBLE SOLUTION), not undefined behaviour here.
    double xi = x0[i];
    if (nbd_[i] == kLowerOnly || nbd_[i] == kBoth) xi = std::max(xi, lower_[i]);
    if (nbd_[i] == kUpperOnly || nbd_[i] == kBoth) xi = std::min(xi, upper_[i]);
    x_[i] = xi;
  }
  bestX_ = x_;
  bestF_ = kInf;
  f_ = kInf;
  iterations_ = 0;
  evaluations_ = 0;
  message_.clear();
  setFortranString(task_, kTaskLength, "START");
  return run();
}

LbfgsbState Lbfgsb::answer(double f, const double* g) {
  assert(state_ == LbfgsbState::Evaluate);
  assert(g != nullptr);
  ++evaluations_;
  bool finite = std::isfinite(f);
  for (int i = 0; i < n_ && finite; ++i) finite = std::isfinite(g[i]);
  if (!finite) {
    finishAtBest();
    return finish(LbfgsbState::Abnormal, "ABNORMAL: NON-FINITE F OR G FROM CALLER");
  }
  f_ = f;
  std::copy(g, g + n_, g_.begin());
  if (f < bestF_) {
    bestF_ = f;
    bestX_ = x_;
  }
  return run();
}

void Lbfgsb::callSetulb() {
  int n = n_, m = options_.m, iprint = -1;
  double factr = options_.factr, pgtol = options_.pgtol;
  setulb_(&n, &m, x_.data(), lower_.data(), upper_.data(), nbd_.data(), &f_, g_.data(), &factr,
          &pgtol, wa_.data(), iwa_.data(), task_, &iprint, csave_, lsave_.data(), isave_.data(),
          dsave_.data(), kTaskLength, kTaskLength);
}

bool Lbfgsb::taskIs(const char* prefix) const {
  return std::strncmp(task_, prefix, std::strlen(prefix)) == 0;
}

// Drives setulb_ until it needs f and g or stops. The tasks it can hand back are FG_START,
// FG_LNSRCH, NEW_X, CONVERGENCE..., ABNORMAL_TERMINATION_IN_LNSRCH and ERROR...; RESTART and
// the line search's WARNINGs stay inside the library.
LbfgsbState Lbfgsb::run() {
  for (;;) {
    callSetulb();
    if (taskIs("FG")) {
      if (evaluations_ >= options_.maxEvaluations) {
        // Mid line search x_ is an unevaluated trial point; hand back the best one instead.
        finishAtBest();
        return finish(LbfgsbState::EvaluationLimit, "STOP: EVALUATION LIMIT REACHED");
      }
      state_ = LbfgsbState::Evaluate;
      return state_;
    }
    if (taskIs("NEW_X")) {
      ++iterations_;
      if (iterations_ >= options_.maxIterations)
        return stopAtIterate(LbfgsbState::IterationLimit, "STOP: ITERATION LIMIT REACHED");
      if (evaluations_ >= options_.maxEvaluations)
        return stopAtIterate(LbfgsbState::EvaluationLimit, "STOP: EVALUATION LIMIT REACHED");
      continue;
    }
    if (taskIs("CONV")) return finish(LbfgsbState::Converged, trimmed(task_, kTaskLength));
    if (taskIs("ABNO")) return finish(LbfgsbState::Abnormal, trimmed(task_, kTaskLength));
    return finish(LbfgsbState::Failed, trimmed(task_, kTaskLength));  // "ERROR: ..." or unknown
  }
}

// At a cap on a fresh iterate. The library runs its convergence tests (projected gradient,
// relative reduction) only when it is re-entered after NEW_X, so re-enter once: if the iterate
// already converged, say so; otherwise the library has moved x_ to an unevaluated trial point,
// and we put the iterate back.
LbfgsbState Lbfgsb::stopAtIterate(LbfgsbState limit, const char* why) {
  const std::vector<double> iterate = x_;
  const double fIterate = f_;
  callSetulb();
  if (taskIs("CONV")) return finish(LbfgsbState::Converged, trimmed(task_, kTaskLength));
  x_ = iterate;
  f_ = fIterate;
  return finish(limit, why);
}

void Lbfgsb::finishAtBest() {
  x_ = bestX_;
  f_ = bestF_;
}

LbfgsbState Lbfgsb::finish(LbfgsbState state, std::string message) {
  state_ = state;
  message_ = std::move(message);
  return state_;
}

}  // namespace lobe::optim
