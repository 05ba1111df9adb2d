#pragma once
// Bound-constrained quasi-Newton minimisation: a reverse-communication wrapper over the
// reference Fortran L-BFGS-B 3.0 (Byrd, Lu, Nocedal, Zhu 1995; Morales, Nocedal 2011) as
// Debian's liblbfgsb ships it. The caller owns f and g; the solver only asks for them.
//
//   lobe::optim::Lbfgsb solver(n);
//   solver.setBounds(lower, upper);
//   for (auto s = solver.start(x0); s == LbfgsbState::Evaluate;)
//     s = solver.answer(f(solver.x()), grad(solver.x()));
//
// One instance per thread; distinct instances may run concurrently (the Fortran keeps all of
// its state in the arrays we hand it, and has no SAVE variables).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

// The L-BFGS-B 3.0 driver (lbfgsb.f, "setulb"). The trailing size_t are gfortran's hidden
// lengths of the CHARACTER*60 arguments task and csave. liblbfgsb ships no header.
extern "C" void setulb_(int* n, int* m, double* x, double* l, double* u, int* nbd, double* f,
                        double* g, double* factr, double* pgtol, double* wa, int* iwa, char* task,
                        int* iprint, char* csave, int* lsave, int* isave, double* dsave,
                        std::size_t task_len, std::size_t csave_len);

namespace lobe::optim {

struct LbfgsbOptions {
  int m = 5;                  // number of limited-memory corrections
  double factr = 1e7;         // relative f tolerance, in units of machine epsilon (L-BFGS-B)
  double pgtol = 1e-5;        // projected-gradient infinity-norm tolerance
  int maxIterations = 200;    // iteration cap (NEW_X count)
  int maxEvaluations = 1000;  // f/g evaluation cap
};

// Evaluate: the caller must answer f and g at x(). Every other state is terminal.
// Abnormal: the line search failed (library), or the caller answered a non-finite f or g.
// Failed: the library rejected the input (e.g. a lower bound above its upper bound).
enum class LbfgsbState { Evaluate, Converged, IterationLimit, EvaluationLimit, Abnormal, Failed };

class Lbfgsb {
 public:
  // Throws lobe::InputError for options outside their domain (m < 1, negative tolerances,
  // caps < 1). n >= 1 is the caller's contract.
  explicit Lbfgsb(int n, LbfgsbOptions options = {});

  int size() const { return n_; }
  const LbfgsbOptions& options() const { return options_; }

  // Bounds per variable; nullptr means unbounded on that side; +-infinity entries too.
  // Takes effect at the next start(); not allowed while a solve waits in Evaluate.
  void setBounds(const double* lower, const double* upper);

  // Starts a solve at x0 (projected into the bounds), abandoning any solve in progress.
  // Returns Evaluate with x() the point to evaluate, or Failed if the library rejects the
  // problem (message() says why).
  LbfgsbState start(const double* x0);

  // The caller answers f and g (size() entries) at x(). Returns Evaluate (x() holds the next
  // point) or a terminal state. A non-finite f or g ends the solve as Abnormal, with x() and
  // f() set to the best point evaluated so far: L-BFGS-B's line search cannot recover from
  // them (its interpolation would turn them into NaN steps).
  LbfgsbState answer(double f, const double* g);

  LbfgsbState state() const { return state_; }

  // The point to evaluate now, or after termination the solution: the last iterate for
  // Converged, IterationLimit and library Abnormal (which restores the iterate before the
  // failed line search); the best evaluated point for EvaluationLimit hit inside a line search
  // and for caller-side Abnormal.
  const double* x() const { return x_.data(); }
  // f at x() after termination (+infinity if nothing finite was ever evaluated).
  double f() const { return f_; }

  // The best point ever evaluated and its f (safety net after Abnormal). Before the first
  // finite evaluation: the projected x0 and +infinity.
  const double* bestX() const { return bestX_.data(); }
  double bestF() const { return bestF_; }

  int iterations() const { return iterations_; }    // completed iterations (NEW_X)
  int evaluations() const { return evaluations_; }  // answer() calls
  // The solver's task string at termination, trimmed, e.g.
  // "CONVERGENCE: NORM_OF_PROJECTED_GRADIENT_<=_PGTOL"; ours for the caps and caller-side
  // abnormal ends ("STOP: ...", "ABNORMAL: ...").
  std::string message() const { return message_; }

 private:
  LbfgsbState run();
  void callSetulb();
  bool taskIs(const char* prefix) const;
  LbfgsbState stopAtIterate(LbfgsbState limit, const char* why);
  LbfgsbState finish(LbfgsbState state, std::string message);
  void finishAtBest();

  static constexpr std::size_t kTaskLength = 60;  // CHARACTER*60 task, csave

  int n_;
  LbfgsbOptions options_;
  std::vector<double> x_, g_, lower_, upper_, bestX_;
  std::vector<int> nbd_;
  std::vector<double> wa_, dsave_;
  std::vector<int> iwa_, isave_, lsave_;
  char task_[kTaskLength];
  char csave_[kTaskLength];
  double f_ = 0.0;
  double bestF_ = 0.0;
  int iterations_ = 0;
  int evaluations_ = 0;
  LbfgsbState state_ = LbfgsbState::Failed;
  std::string message_ = "NOT STARTED";
};

// Calls of the interposed L-BFGS-B timer_ made on the calling thread. Exists so a test can
// prove that our no-op timer_ (Lbfgsb.cpp) replaced the library's.
std::uint64_t lbfgsbTimerCallsOnThisThread();

}  // namespace lobe::optim
