/// \file
/// \brief Peer benchmark (issue 5): impactkit's double-mass master (the paper's Example 1, eq. 46)
/// in Siconos 4.4's C++ kernel, integrated by Moreau-Jean time stepping (theta = 1/2, Newton impact
/// law, LCP one-step problem), timed and with its impacts listed so that the run can be checked
/// against `impactkit simulate --example double-mass --integrator exact` before its speed is
/// compared.
///
/// Usage: siconos_double_mass [--t-end T] [--step H] [--theta THETA] [--csv FILE] [--print-impacts
/// N]
///
/// The system is written out here instead of taken from impactkit::core::doubleMassExample(): this
/// executable is C++17 (Boost 1.74's uBLAS in the Siconos headers does not compile as C++20) and
/// must not depend on the toolkit it is compared with. The numbers are those of
/// core/src/examples/examples.cpp; the impact-time comparison of benchmarks/peers/README.md is what
/// shows that both are one system.

#include <SiconosKernel.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

/// Exit codes as in the impactkit CLI: 2 bad input, 3 numerical (here: Siconos) failure.
constexpr int kExitBadInput = 2;
constexpr int kExitSolverFailure = 3;

/// A contact counts as impacting in a step when its LCP impulse Lambda_k (Siconos' lambda(1), N s)
/// exceeds this. Lemke's method returns exact zeros for inactive complementarity pairs, so the
/// threshold only has to sit above round-off of the pivoting, far below any physical impulse here.
constexpr double kImpulseThreshold = 1e-12;

/// Example 1 (eq. 46), the parameters of impactkit::core::DoubleMassParameters and the master's
/// initial state of doubleMassExample(): masses on spring-dampers, the upper one forced, each with
/// a stop, gap g = W^T q + g_r with W = I.
struct DoubleMass {
  double m1 = 2.0, m2 = 2.0;        // kg
  double k1 = 1.0, k2 = 1.0;        // N/m
  double c1 = 0.02, c2 = 0.02;      // N s/m
  double g_r1 = -1.6, g_r2 = -1.5;  // m
  double f0 = 5.0;                  // N, on mass 2: f(t) = (0, f0 cos(omega t))
  double omega = 3.0;               // rad/s
  double restitution = 0.8;         // both contacts
  double q1 = 1.6, q2 = 1.8;        // master q(0), m
  double u1 = 1.0, u2 = 1.0;        // master u(0), m/s
};

struct Options {
  double t_end = 200.0;
  double step = 1e-4;
  double theta = 0.5;
  std::string csv;
  int print_impacts = 8;
};

/// Thrown for a bad command line; main prints it and exits with kExitBadInput.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void printUsage(std::ostream& out) {
  out << "usage: siconos_double_mass [--t-end T] [--step H] [--theta THETA] [--csv FILE] "
         "[--print-impacts N]\n"
         "  --t-end T          horizon in s (default 200)\n"
         "  --step H           Moreau-Jean step in s (default 1e-4)\n"
         "  --theta THETA      Moreau-Jean theta in [0.5, 1] (default 0.5)\n"
         "  --csv FILE         write every impact as t,contact,impulse (one line each)\n"
         "  --print-impacts N  how many impact times to print (default 8)\n";
}

double parsePositive(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    throw BadInput(option + ": '" + text + "' is not a number");
  }
  if (used != text.size()) throw BadInput(option + ": '" + text + "' is not a number");
  if (!(value > 0.0) || !std::isfinite(value))
    throw BadInput(option + " must be a finite number > 0");
  return value;
}

Options parseOptions(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      printUsage(std::cout);
      std::exit(0);
    }
    if (i + 1 >= argc) throw BadInput(arg + ": missing value (or unknown option; see --help)");
    const std::string value = argv[++i];
    if (arg == "--t-end") {
      o.t_end = parsePositive(arg, value);
    } else if (arg == "--step") {
      o.step = parsePositive(arg, value);
    } else if (arg == "--theta") {
      o.theta = parsePositive(arg, value);
      if (o.theta < 0.5 || o.theta > 1.0) throw BadInput("--theta must lie in [0.5, 1]");
    } else if (arg == "--csv") {
      o.csv = value;
    } else if (arg == "--print-impacts") {
      const double n = parsePositive(arg, value);
      if (n != std::floor(n)) throw BadInput("--print-impacts must be a whole number");
      o.print_impacts = static_cast<int>(n);
    } else {
      throw BadInput("unknown option '" + arg + "' (see --help)");
    }
  }
  if (o.step > o.t_end) throw BadInput("--step must not exceed --t-end");
  return o;
}

/// f_ext(t) as a Siconos VectorFunctionOfTime: handed over as a function pointer (no plugin library
/// to build or load); z = (f0, omega) carries the parameters.
void harmonicForce(double t, unsigned int size, double* f_ext, unsigned int size_z, double* z) {
  (void)size_z;  // always 2: set in main
  for (unsigned int i = 0; i < size; ++i) f_ext[i] = 0.0;
  f_ext[1] = z[0] * std::cos(z[1] * t);
}

struct Impact {
  double t;
  int contact;  // 1 or 2
  double impulse;
};

int run(const Options& o) {
  const DoubleMass p;
  constexpr unsigned int kDof = 2;
  const double t0 = 0.0;

  // --- the dynamical system M q'' + C q' + K q = f_ext(t) + W Lambda (Siconos'
  // LagrangianLinearTIDS)
  SP::SiconosVector q0(new SiconosVector(kDof));
  SP::SiconosVector v0(new SiconosVector(kDof));
  (*q0)(0) = p.q1;
  (*q0)(1) = p.q2;
  (*v0)(0) = p.u1;
  (*v0)(1) = p.u2;
  SP::SimpleMatrix mass(new SimpleMatrix(kDof, kDof));
  (*mass)(0, 0) = p.m1;
  (*mass)(1, 1) = p.m2;
  SP::SimpleMatrix stiffness(new SimpleMatrix(kDof, kDof));
  (*stiffness)(0, 0) = p.k1 + p.k2;
  (*stiffness)(0, 1) = -p.k2;
  (*stiffness)(1, 0) = -p.k2;
  (*stiffness)(1, 1) = p.k2;
  SP::SimpleMatrix damping(new SimpleMatrix(kDof, kDof));
  (*damping)(0, 0) = p.c1 + p.c2;
  (*damping)(0, 1) = -p.c2;
  (*damping)(1, 0) = -p.c2;
  (*damping)(1, 1) = p.c2;
  SP::LagrangianLinearTIDS master(new LagrangianLinearTIDS(q0, v0, mass, stiffness, damping));
  SP::SiconosVector z(new SiconosVector(2));
  (*z)(0) = p.f0;
  (*z)(1) = p.omega;
  master->setzPtr(z);
  master->setComputeFExtFunction(&harmonicForce);

  // --- one interaction per contact: y_i = W_i^T q + g_r,i with W = I, Newton's law with e_i.
  // One interaction per stop, so that each stop is activated and released on its own gap.
  const double g_r[kDof] = {p.g_r1, p.g_r2};
  std::vector<SP::Interaction> contacts;
  SP::NonSmoothDynamicalSystem nsds(new NonSmoothDynamicalSystem(t0, o.t_end));
  nsds->insertDynamicalSystem(master);
  for (unsigned int i = 0; i < kDof; ++i) {
    SP::SimpleMatrix H(new SimpleMatrix(1, kDof));
    (*H)(0, i) = 1.0;
    SP::SiconosVector b(new SiconosVector(1));
    (*b)(0) = g_r[i];
    SP::NonSmoothLaw law(new NewtonImpactNSL(p.restitution));
    SP::Relation relation(new LagrangianLinearTIR(H, b));
    SP::Interaction contact(new Interaction(law, relation));
    nsds->link(contact, master);
    contacts.push_back(contact);
  }

  // --- Moreau-Jean, LCP (Lemke, the Siconos default), fixed step
  SP::MoreauJeanOSI osi(new MoreauJeanOSI(o.theta));
  SP::TimeDiscretisation td(new TimeDiscretisation(t0, o.step));
  SP::OneStepNSProblem lcp(new LCP());
  SP::TimeStepping sim(new TimeStepping(nsds, td, osi, lcp));

  std::ofstream csv;
  if (!o.csv.empty()) {
    csv.open(o.csv);
    if (!csv) throw BadInput("--csv: cannot open '" + o.csv + "' for writing");
    csv << "t,contact,impulse\n" << std::setprecision(17);
  }

  std::vector<Impact> first;
  long long steps = 0, impulse_steps = 0, contact_steps = 0;
  long long impacts[kDof] = {0, 0};
  bool was_active[kDof] = {false, false};

  const auto wall0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  while (sim->hasNextEvent()) {
    sim->computeOneStep();
    ++steps;
    bool any_impulse = false, any_contact = false;
    for (unsigned int i = 0; i < kDof; ++i) {
      const double impulse = contacts[i]->lambda(1)->getValue(0);
      const bool active = impulse > kImpulseThreshold;
      any_impulse = any_impulse || active;
      any_contact = any_contact || active || contacts[i]->y(0)->getValue(0) <= 0.0;
      // An impact is the first step of a run of steps with an impulse on that contact; a contact
      // held closed (a run of impulses h * lambda) is one impact.
      if (active && !was_active[i]) {
        ++impacts[i];
        const Impact hit{sim->nextTime(), static_cast<int>(i) + 1, impulse};
        if (static_cast<int>(first.size()) < o.print_impacts) first.push_back(hit);
        if (csv) csv << hit.t << ',' << hit.contact << ',' << hit.impulse << '\n';
      }
      was_active[i] = active;
    }
    impulse_steps += any_impulse ? 1 : 0;
    contact_steps += any_contact ? 1 : 0;
    sim->nextStep();
  }
  const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (csv) {
    csv.flush();
    if (!csv) throw std::runtime_error("--csv: writing '" + o.csv + "' failed");
  }

  const SiconosVector& q = *master->q();
  const SiconosVector& v = *master->velocity();
  std::cout << std::setprecision(6)
            << "siconos_double_mass: Siconos kernel, MoreauJeanOSI theta = " << o.theta
            << ", LCP (Lemke), h = " << o.step << " s, t_end = " << o.t_end << " s\n"
            << "steps            " << steps << '\n'
            << "wall time        " << wall << " s\n"
            << "cpu time         " << cpu << " s\n"
            << "us per step      " << 1e6 * wall / static_cast<double>(steps) << " (wall), "
            << 1e6 * cpu / static_cast<double>(steps) << " (cpu)\n"
            << "impulse steps    " << impulse_steps << " (LCP impulse > " << kImpulseThreshold
            << " N s)\n"
            << "contact steps    " << contact_steps << " (impulse or gap <= 0)\n"
            << "impacts          " << impacts[0] + impacts[1] << " (contact 1: " << impacts[0]
            << ", contact 2: " << impacts[1] << ")\n"
            << std::setprecision(10) << "final state      t = " << sim->startingTime() << "  q = ("
            << q(0) << ", " << q(1) << ")  u = (" << v(0) << ", " << v(1) << ")\n"
            << "first impacts    t [s], contact, impulse [N s]\n";
  for (const Impact& hit : first) {
    std::cout << "  " << std::setprecision(10) << hit.t << "  " << hit.contact << "  "
              << std::setprecision(6) << hit.impulse << '\n';
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(parseOptions(argc, argv));
  } catch (const BadInput& e) {
    std::cerr << "siconos_double_mass: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const std::exception& e) {
    // Siconos::exception derives from std::exception.
    std::cerr << "siconos_double_mass: Siconos failed: " << e.what() << '\n';
    return kExitSolverFailure;
  }
}
