#include "impactkit/core/integrators/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <string>

namespace impactkit::core {

namespace {
// CVodeGetReturnFlagName returns a string the caller must free (SUNDIALS allocates it).
std::string returnFlagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string text = name != nullptr ? name : "unknown flag";
  std::free(name);
  return text;
}
}  // namespace

struct CvodeIntegrator::Impl {
  int n = 0;
  int nroots = 0;
  IntegratorOptions options;
  RhsFunction rhs;
  RootFunction root;
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  N_Vector work = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  void* mem = nullptr;
  bool initialised = false;
  std::vector<int> roots_found;
  std::string last_message;    // CVODE's error message (from the error handler)
  std::string callback_error;  // an exception escaping a user callback
  long reinits = 0;
  const Eigen::MatrixXd* jacobian = nullptr;  // the phase's constant Jacobian (setJacobian)
  const std::atomic<bool>* stop = nullptr;    // setStopFlag
  bool stopped = false;                       // a callback saw the stop flag
  IntegratorStatistics finished;              // counters of the phases before the last reinit

  IntegratorStatistics current() const {
    IntegratorStatistics s;
    long v = 0;
    CVodeGetNumSteps(mem, &v);
    s.steps = v;
    CVodeGetNumRhsEvals(mem, &v);
    s.rhs_evaluations = v;
    CVodeGetNumGEvals(mem, &v);
    s.root_evaluations = v;
    CVodeGetNumJacEvals(mem, &v);
    s.jacobian_evaluations = v;
    return s;
  }

  ~Impl() {
    if (mem != nullptr) CVodeFree(&mem);
    if (LS != nullptr) SUNLinSolFree(LS);
    if (A != nullptr) SUNMatDestroy(A);
    if (work != nullptr) N_VDestroy(work);
    if (y != nullptr) N_VDestroy(y);
    if (ctx != nullptr) SUNContext_Free(&ctx);
  }

  void check(int flag, const char* call) const {
    if (flag < 0) {
      std::ostringstream os;
      os << "CVODE " << call << " failed: " << returnFlagName(flag);
      if (!last_message.empty()) os << " (" << last_message << ")";
      throw IntegratorError(os.str());
    }
  }

  /// The stop flag is set: remember it, so that advance() reports a stop, not a failure.
  bool stopRequested() {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) stopped = true;
    return stopped;
  }

  static int rhsCallback(realtype t, N_Vector yv, N_Vector ydot, void* data) {
    auto* self = static_cast<Impl*>(data);
    if (self->stopRequested()) return -1;  // unrecoverable: CVode returns at once
    try {
      const Eigen::Map<const Eigen::VectorXd> ym(N_VGetArrayPointer(yv), self->n);
      Eigen::Map<Eigen::VectorXd> dm(N_VGetArrayPointer(ydot), self->n);
      self->rhs(t, ym, dm);
      return dm.allFinite() ? 0 : 1;  // recoverable: CVODE retries with a smaller step
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
  }

  static int rootCallback(realtype t, N_Vector yv, realtype* gout, void* data) {
    auto* self = static_cast<Impl*>(data);
    if (self->stopRequested()) return -1;
    try {
      const Eigen::Map<const Eigen::VectorXd> ym(N_VGetArrayPointer(yv), self->n);
      Eigen::Map<Eigen::VectorXd> gm(gout, self->nroots);
      self->root(t, ym, gm);
      return 0;
    } catch (const std::exception& e) {
      self->callback_error = e.what();
      return -1;
    }
  }

  /// The phase's constant Jacobian into CVODE's dense matrix (both column-major, n x n): O(n^2)
  /// instead of n right-hand sides of difference quotients.
  static int jacobianCallback(realtype /*t*/, N_Vector /*y*/, N_Vector /*fy*/, SUNMatrix J,
                              void* data, N_Vector /*tmp1*/, N_Vector /*tmp2*/, N_Vector /*tmp3*/) {
    auto* self = static_cast<Impl*>(data);
    if (self->stopRequested()) return -1;
    const Eigen::MatrixXd& source = *self->jacobian;
    std::copy(source.data(), source.data() + source.size(), SUNDenseMatrix_Data(J));
    return 0;
  }

  static void errorHandler(int /*code*/, const char* /*module*/, const char* /*function*/,
                           char* message, void* data) {
    static_cast<Impl*>(data)->last_message = message;
  }
};

CvodeIntegrator::CvodeIntegrator(int dimension, int roots, const IntegratorOptions& options,
                                 RhsFunction rhs, RootFunction root)
    : impl_(std::make_unique<Impl>()) {
  if (dimension < 1) throw std::invalid_argument("CvodeIntegrator: dimension must be >= 1");
  if (roots < 0) throw std::invalid_argument("CvodeIntegrator: roots must be >= 0");
  if (!(options.rtol > 0.0) || !(options.atol > 0.0)) {
    throw std::invalid_argument("rtol/atol: must be positive");
  }
  auto& p = *impl_;
  p.n = dimension;
  p.nroots = roots;
  p.options = options;
  p.rhs = std::move(rhs);
  p.root = std::move(root);
  p.roots_found.assign(static_cast<std::size_t>(roots), 0);
  if (SUNContext_Create(nullptr, &p.ctx) != 0) throw IntegratorError("SUNContext_Create failed");
  p.y = N_VNew_Serial(dimension, p.ctx);
  p.work = N_VNew_Serial(dimension, p.ctx);
  p.A = SUNDenseMatrix(dimension, dimension, p.ctx);
  if (p.y == nullptr || p.work == nullptr || p.A == nullptr) {
    throw IntegratorError("CVODE: allocation of vectors or matrix failed");
  }
  N_VConst(0.0, p.y);
  p.LS = SUNLinSol_Dense(p.y, p.A, p.ctx);
  p.mem = CVodeCreate(options.method == IntegrationMethod::Adams ? CV_ADAMS : CV_BDF, p.ctx);
  if (p.LS == nullptr || p.mem == nullptr) throw IntegratorError("CVodeCreate failed");
  p.check(CVodeSetErrHandlerFn(p.mem, &Impl::errorHandler, &p), "CVodeSetErrHandlerFn");
}

CvodeIntegrator::~CvodeIntegrator() = default;
CvodeIntegrator::CvodeIntegrator(CvodeIntegrator&&) noexcept = default;
CvodeIntegrator& CvodeIntegrator::operator=(CvodeIntegrator&&) noexcept = default;

void CvodeIntegrator::reinit(double t0, const Eigen::Ref<const Eigen::VectorXd>& y0) {
  auto& p = *impl_;
  if (y0.size() != p.n) throw std::invalid_argument("CvodeIntegrator::reinit: wrong state size");
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(p.y), p.n) = y0;
  if (!p.initialised) {
    p.check(CVodeInit(p.mem, &Impl::rhsCallback, t0, p.y), "CVodeInit");
    p.check(CVodeSetUserData(p.mem, &p), "CVodeSetUserData");
    p.check(CVodeSStolerances(p.mem, p.options.rtol, p.options.atol), "CVodeSStolerances");
    p.check(CVodeSetLinearSolver(p.mem, p.LS, p.A), "CVodeSetLinearSolver");
    p.check(CVodeSetMaxNumSteps(p.mem, p.options.max_internal_steps), "CVodeSetMaxNumSteps");
    if (p.options.max_step > 0.0)
      p.check(CVodeSetMaxStep(p.mem, p.options.max_step), "CVodeSetMaxStep");
    if (p.nroots > 0) {
      p.check(CVodeRootInit(p.mem, p.nroots, &Impl::rootCallback), "CVodeRootInit");
      p.check(CVodeSetNoInactiveRootWarn(p.mem), "CVodeSetNoInactiveRootWarn");
    }
    p.initialised = true;
  } else {
    // CVodeReInit resets CVODE's counters: keep the finished phase's.
    const IntegratorStatistics c = p.current();
    p.finished.steps += c.steps;
    p.finished.rhs_evaluations += c.rhs_evaluations;
    p.finished.root_evaluations += c.root_evaluations;
    p.finished.jacobian_evaluations += c.jacobian_evaluations;
    p.check(CVodeReInit(p.mem, t0, p.y), "CVodeReInit");
    ++p.reinits;
  }
  // nullptr restores CVODE's difference quotients. After CVode(Re)Init CVODE evaluates a fresh
  // Jacobian at its first step, so a new phase never uses the last phase's matrix.
  p.check(CVodeSetJacFn(p.mem, p.jacobian != nullptr ? &Impl::jacobianCallback : nullptr),
          "CVodeSetJacFn");
}

void CvodeIntegrator::setJacobian(const Eigen::MatrixXd* jacobian) {
  auto& p = *impl_;
  if (jacobian != nullptr && (jacobian->rows() != p.n || jacobian->cols() != p.n)) {
    throw std::invalid_argument("CvodeIntegrator::setJacobian: expected an n x n matrix");
  }
  p.jacobian = jacobian;
}

void CvodeIntegrator::setStopFlag(const std::atomic<bool>* stop) {
  impl_->stop = stop;
}

void CvodeIntegrator::setRootDirections(const std::vector<int>& directions) {
  auto& p = *impl_;
  if (static_cast<int>(directions.size()) != p.nroots) {
    throw std::invalid_argument("CvodeIntegrator::setRootDirections: wrong number of roots");
  }
  if (p.nroots == 0) return;
  std::vector<int> d = directions;  // CVODE takes a non-const pointer and copies
  p.check(CVodeSetRootDirection(p.mem, d.data()), "CVodeSetRootDirection");
}

void CvodeIntegrator::setStopTime(double t_stop) {
  impl_->check(CVodeSetStopTime(impl_->mem, t_stop), "CVodeSetStopTime");
}

CvodeIntegrator::Status CvodeIntegrator::advance(double t_out, double& t,
                                                 Eigen::Ref<Eigen::VectorXd> y) {
  auto& p = *impl_;
  if (!p.initialised) throw std::logic_error("CvodeIntegrator::advance before reinit");
  realtype tret = 0.0;
  p.last_message.clear();
  const int flag = CVode(p.mem, t_out, p.y, &tret, CV_NORMAL);
  if (flag < 0 && p.stopped) {
    realtype t_stopped = tret;
    (void)CVodeGetCurrentTime(p.mem, &t_stopped);
    std::ostringstream os;
    os.precision(17);
    os << "stop requested; CVODE stopped at t = " << t_stopped;
    throw RunStopped(os.str(), t_stopped);
  }
  if (flag < 0) {
    std::ostringstream os;
    // tret is not set when CVode fails: report the integrator's own time.
    realtype t_failed = tret;
    (void)CVodeGetCurrentTime(p.mem, &t_failed);
    os << "CVODE failed at t = " << t_failed << ": " << returnFlagName(flag);
    if (!p.callback_error.empty()) os << " (" << p.callback_error << ")";
    if (!p.last_message.empty()) os << " (" << p.last_message << ")";
    throw IntegratorError(os.str());
  }
  t = tret;
  y = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(p.y), p.n);
  if (flag == CV_ROOT_RETURN) {
    p.check(CVodeGetRootInfo(p.mem, p.roots_found.data()), "CVodeGetRootInfo");
    return Status::Root;
  }
  if (flag == CV_TSTOP_RETURN) return Status::StopTime;
  return Status::ReachedOutput;
}

const std::vector<int>& CvodeIntegrator::rootsFound() const {
  return impl_->roots_found;
}

void CvodeIntegrator::dky(double t, int k, Eigen::Ref<Eigen::VectorXd> out) const {
  auto& p = *impl_;
  p.check(CVodeGetDky(p.mem, t, k, p.work), "CVodeGetDky");
  out = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(p.work), p.n);
}

double CvodeIntegrator::internalTime() const {
  realtype t = 0.0;
  impl_->check(CVodeGetCurrentTime(impl_->mem, &t), "CVodeGetCurrentTime");
  return t;
}

double CvodeIntegrator::lastStepSize() const {
  realtype h = 0.0;
  impl_->check(CVodeGetLastStep(impl_->mem, &h), "CVodeGetLastStep");
  return h;
}

IntegratorStatistics CvodeIntegrator::statistics() const {
  const auto& p = *impl_;
  IntegratorStatistics s = p.finished;
  s.reinitialisations = p.reinits;
  if (!p.initialised) return s;
  const IntegratorStatistics c = p.current();
  s.steps += c.steps;
  s.rhs_evaluations += c.rhs_evaluations;
  s.root_evaluations += c.root_evaluations;
  s.jacobian_evaluations += c.jacobian_evaluations;
  return s;
}

int CvodeIntegrator::dimension() const {
  return impl_->n;
}

}  // namespace impactkit::core
