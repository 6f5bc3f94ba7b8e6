#include "formpursuit/loop/sampled_data.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "formpursuit/design/design.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/exosystem.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/numerics/spectral.hpp"
#include "formpursuit/numerics/strong_components.hpp"
#include "formpursuit/ode/structured_propagator.hpp"
#include "loop/held_flow.hpp"

namespace formpursuit {

// The command line reads --sample-period by the range table: its lower bound is this one.
static_assert(ranges::sample_period.lo == kMinSamplePeriod);
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// expm([[A, B], [0, 0]] T) split into (expm(A T), int_0^T expm(A s) ds B).
std::pair<MatrixXd, MatrixXd> zoh(const MatrixXd& A, const MatrixXd& B, double T) {
  const Index n = A.rows(), m = B.cols();
  MatrixXd M = MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * T;
  M.topRightCorner(n, m) = B * T;
  const MatrixXd E = M.exp();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

/// ehat_i (3 x dim) as a map of the physical state: e_i for a seer, eta_i - Pi theta_i - phi_i h_i blind.
MatrixXd ehat_map(const Scenario& scenario, const StateLayout& s, std::size_t i) {
  const auto& o = s.drones[i];
  const MatrixXd Pi = target_Pi(scenario.target.order);
  MatrixXd E = MatrixXd::Zero(3, s.dim);
  if (o.theta < 0) {
    E.block(0, o.x, 3, 3).setIdentity();
    E.block(0, s.v0, 3, s.v0_dim) = -Pi;
  } else {
    E.block(0, o.eta, 3, 3).setIdentity();
    E.block(0, o.theta, 3, s.v0_dim) = -Pi;
  }
  if (o.h_dim > 0) E.block(0, o.h, 3, o.h_dim) = -scenario.drones[i].formation.phi;
  return E;
}

/// The sampled-loop integrator: s(k+1) = Ad s(k) at the samples; between them (when a hold
/// generator is given) the row at t = t_k + tau is expm(Ac tau) s(k): the continuous part
/// propagated exactly under the held input, the discrete states constant (detail::HeldFlow).
class SampledIntegrator final : public Integrator {
 public:
  SampledIntegrator(MatrixXd Ad, const MatrixXd& hold, double T) : Ad_(std::move(Ad)), T_(T) {
    if (hold.size() != 0) flow_.emplace(hold, T);
  }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override {
    if (x0.size() != Ad_.rows()) throw std::invalid_argument("sampled integrator: state size mismatch");
    IntegrationResult r;
    if (flow_) flow_->clear();
    // Samples are counted from the last output time that was one (`anchor`), as when every
    // output was a sample: those rows are the same products Ad^n s as before.
    VectorXd x = x0, next(x.size()), between(x.size());
    double anchor = times.empty() ? 0.0 : times.front();
    long done = 0;  // samples applied since the anchor
    for (std::size_t k = 0; k < times.size(); ++k) {
      const VectorXd* out = &x;
      if (k > 0) {
        if (!(times[k] > times[k - 1])) throw std::invalid_argument("sampled integrator: output times must be increasing");
        const SamplePosition p = sample_position(times[k], anchor, T_);
        if (p.tau > 0.0 && !flow_)
          throw std::invalid_argument("sampled integrator: output times must be increasing multiples of T "
                                      "(no hold generator for the rows between samples)");
        for (long j = done; j < p.samples; ++j) { next.noalias() = Ad_ * x; x.swap(next); }
        r.stats.steps += std::max(0L, p.samples - done);
        done = std::max(done, p.samples);
        if (p.tau == 0.0) {
          anchor = times[k];
          done = 0;
        } else {
          flow_->apply(p.tau, x, between, r.stats);
          out = &between;
        }
      }
      r.outputs = k + 1;
      if (!observer(k, times[k], *out)) { r.stopped_early = true; break; }
    }
    r.stats.expm_evaluations += 1;
    r.stats.last_step = T_;
    return r;
  }
  std::string name() const override { return "sampled-exact"; }

 private:
  MatrixXd Ad_;
  double T_;
  std::optional<detail::HeldFlow> flow_;  ///< the rows between samples (none without a hold generator)
};

}  // namespace

DiscreteController discretise_controller(const DroneDesign& design, double T) {
  auto [Gc_d, Gin_d] = zoh(design.Gc, design.Gin, T);
  return DiscreteController{std::move(Gc_d), std::move(Gin_d)};
}

MatrixXd sampled_hold_generator(const ClosedLoopSystem& system) {
  if (system.coordinates() != Coordinates::physical || system.controller() != Controller::robust)
    throw std::invalid_argument("sampled_hold_generator: the robust loop in physical coordinates is needed");
  const StateLayout& s = system.layout();
  // Discrete states (eta, theta, z) are held over the period: zero rows in the continuous
  // generator make them augmented constants of the exact propagator of (x_i, v0, h_i).
  MatrixXd Ac = MatrixXd(system.A());
  for (const auto& o : s.drones) {
    Ac.middleRows(o.eta, 3).setZero();
    if (o.theta >= 0) Ac.middleRows(o.theta, s.v0_dim).setZero();
    Ac.middleRows(o.z, o.z_dim).setZero();
  }
  return Ac;
}

MatrixXd sampled_transition(const Scenario& scenario, const GraphAnalysis&, const NetworkDesign& design,
                            const ClosedLoopSystem& system, double T, TransitionExponential exponential) {
  if (!(T > 0.0) || !std::isfinite(T)) throw std::invalid_argument("sampled_transition: T must be positive");
  if (system.coordinates() != Coordinates::physical || system.controller() != Controller::robust)
    throw std::invalid_argument("sampled_transition: the robust loop in physical coordinates is needed");
  const StateLayout& s = system.layout();
  const MatrixXd A = MatrixXd(system.A());
  std::vector<std::pair<Index, Index>> euler;  // (offset, size) of eta / theta blocks
  for (const auto& o : s.drones) {
    euler.emplace_back(o.eta, 3);
    if (o.theta >= 0) euler.emplace_back(o.theta, s.v0_dim);
  }
  MatrixXd Ad;
  if (exponential == TransitionExponential::dense) {
    Ad = (sampled_hold_generator(system) * T).exp();
  } else {
    StructuredPropagator propagator(SparseMatrixCSR(sampled_hold_generator(system).sparseView()));
    propagator.select(T);
    Ad = propagator.dense();
  }
  for (auto [off, n] : euler) {  // forward Euler: s(k+1) = s(k) + T f(s(k))
    Ad.middleRows(off, n) = T * A.middleRows(off, n);
    Ad.block(off, off, n, n) += MatrixXd::Identity(n, n);
  }
  for (std::size_t i = 0; i < s.drones.size(); ++i) {  // ZOH IMC law
    const auto& o = s.drones[i];
    const DiscreteController c = discretise_controller(design.drones[i], T);
    Ad.middleRows(o.z, o.z_dim) = c.Gin_d * ehat_map(scenario, s, i);
    Ad.block(o.z, o.z, o.z_dim, o.z_dim) += c.Gc_d;
  }
  return Ad;
}

double radius_without_neutral_modes(const MatrixXd& M, const StateLayout& s, long d) {
  const Index n = s.dim, dim = M.rows();
  // The exosystem (v0, h_i) is a source block: its rows read only itself.
  std::vector<char> exo(static_cast<std::size_t>(dim), 0);
  for (Index c = 0; c < s.v0_dim; ++c) exo[static_cast<std::size_t>(s.v0 + c)] = 1;
  for (const auto& o : s.drones)
    for (Index c = 0; c < o.h_dim; ++c) exo[static_cast<std::size_t>(o.h + c)] = 1;
  std::vector<Index> keep, where(static_cast<std::size_t>(dim), -1);
  for (Index r = 0; r < dim; ++r)
    if (!exo[static_cast<std::size_t>(r)]) {
      where[static_cast<std::size_t>(r)] = static_cast<Index>(keep.size());
      keep.push_back(r);
    }
  const Index k = static_cast<Index>(keep.size());
  MatrixXd R(k, k);
  for (Index a = 0; a < k; ++a)
    for (Index b = 0; b < k; ++b) R(a, b) = M(keep[static_cast<std::size_t>(a)], keep[static_cast<std::size_t>(b)]);
  // The consensus-neutral eigenvectors, one per axis (eigenvalue exactly 1, see the header).
  MatrixXd V = MatrixXd::Zero(k, 3);
  const long N = static_cast<long>(s.drones.size());
  for (Index a = 0; a < 3; ++a) {
    for (const auto& o : s.drones) {
      V(where[static_cast<std::size_t>(o.eta + a)], a) = 1.0;
      if (o.theta >= 0) V(where[static_cast<std::size_t>(o.theta + a)], a) = 1.0;
    }
    for (long l = 0; l < d; ++l)
      for (long j = 0; j < N; ++j) {
        const Index base = n + 6 * (l * N + j);
        V(where[static_cast<std::size_t>(base + a)], a) = 1.0;
        V(where[static_cast<std::size_t>(base + 3 + a)], a) = 1.0;
      }
  }
  // Wielandt deflation R - V W^T with W^T V = I moves the three eigenvalues 1 to 0 and keeps
  // every other one, for any such W. W's column a is supported on the first strongly connected
  // component of R (dependencies first) that holds a state of V's column a: the update then
  // only adds entries of rows downstream of that component in its columns, so R stays block
  // triangular over the same components and its spectrum is the union of small diagonal
  // blocks' (per drone and axis on an acyclic graph) instead of one k x k eigenvalue problem.
  const auto components = strongly_connected_components(SparseMatrixCSR(R.sparseView()));
  std::vector<Index> component_of(static_cast<std::size_t>(k), 0);
  for (std::size_t c = 0; c < components.size(); ++c)
    for (Index r : components[c]) component_of[static_cast<std::size_t>(r)] = static_cast<Index>(c);
  MatrixXd W = MatrixXd::Zero(k, 3);
  for (Index a = 0; a < 3; ++a) {
    Index first = static_cast<Index>(components.size());
    for (Index r = 0; r < k; ++r)
      if (V(r, a) != 0.0) first = std::min(first, component_of[static_cast<std::size_t>(r)]);
    if (first == static_cast<Index>(components.size()))
      throw std::logic_error("radius_without_neutral_modes: no consensus state on an axis");
    for (Index r : components[static_cast<std::size_t>(first)]) W(r, a) = V(r, a);
    W.col(a) /= W.col(a).squaredNorm();
  }
  R -= V * W.transpose();
  // Any matrix is block triangular over its own components: take them again on the deflated
  // matrix (the same ones, by the argument above, but this needs no argument to be exact).
  double rho = 0.0;
  for (const auto& c : strongly_connected_components(SparseMatrixCSR(R.sparseView()))) {
    MatrixXd block(static_cast<Index>(c.size()), static_cast<Index>(c.size()));
    for (std::size_t a = 0; a < c.size(); ++a)
      for (std::size_t b = 0; b < c.size(); ++b) block(static_cast<Index>(a), static_cast<Index>(b)) = R(c[a], c[b]);
    rho = std::max(rho, spectral_radius(block));
  }
  return rho;
}

SampledStability sampled_stability(const Scenario& scenario, const NetworkCertificate& cert, double T) {
  const ClosedLoopSystem system(scenario, cert.graph, cert.design, Coordinates::physical);
  return sampled_stability(scenario, cert, system, T);
}

SampledStability sampled_stability(const Scenario& scenario, const NetworkCertificate& cert,
                                   const ClosedLoopSystem& system, double T) {
  if (!(std::isfinite(T) && T >= kMinSamplePeriod)) {
    std::ostringstream msg;
    msg << "sample period " << T << " s: expected a finite T >= " << kMinSamplePeriod
        << " s (below it the sampled loop's radii round to 1 and stability cannot be resolved)";
    throw UsageError(msg.str());
  }
  SampledStability r;
  r.T = T;
  // Both network blocks from the graph's spectrum (no N x N matrix): the consensus map
  // I - T mu_eta L has eigenvalues 1 - T mu_eta lambda, and the theta map splits per
  // eigenvalue of L1 as the continuous theta-error matrix does.
  double scale = 1.0;
  for (const auto& lambda : cert.graph.L_eigenvalues) scale = std::max(scale, std::abs(lambda));
  for (const auto& lambda : cert.graph.L_eigenvalues)
    if (std::abs(lambda) > 1e-9 * scale)  // the zero eigenvalue is the neutral consensus mode
      r.consensus_radius = std::max(r.consensus_radius, std::abs(1.0 - T * scenario.gains.mu_eta * lambda));
  r.theta_radius = sampled_theta_error_radius(cert.graph.L1_eigenvalues, cert.design.riccati, scenario.target.order,
                                              scenario.gains.mu_theta, T);
  r.spectral_radius = std::max(r.consensus_radius, r.theta_radius);
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    const Drone& drone = scenario.drones[i];
    const DroneDesign& dd = cert.design.drones[i];
    const DiscreteController c = discretise_controller(dd, T);
    const Index nz = dd.controller_dim();
    const double tau = drone_lag(scenario, i);
    MatrixXd M;
    if (tau == 0.0) {
      const auto [Phi_x, Gamma] = zoh(drone_A(drone.k_nominal + drone.w), drone_B(), T);
      M.resize(6 + nz, 6 + nz);
      M << Phi_x, Gamma * dd.K, c.Gin_d * drone_C(), c.Gc_d;
    } else {
      // With a lag the continuous part is col(x_i, a_i) driven by the held z_i:
      // [x; a]' = [[A_i, B_i], [0, -I/tau]] [x; a] + [0; K_i / tau] z(k).
      MatrixXd Ac = MatrixXd::Zero(9, 9), Bc = MatrixXd::Zero(9, nz);
      Ac.topLeftCorner(6, 6) = drone_A(drone.k_nominal + drone.w);
      Ac.block(0, 6, 6, 3) = drone_B();
      Ac.block(6, 6, 3, 3) = -MatrixXd::Identity(3, 3) / tau;
      Bc.bottomRows(3) = dd.K / tau;
      const auto [Phi_xa, Gamma] = zoh(Ac, Bc, T);
      MatrixXd Cxa = MatrixXd::Zero(3, 9);
      Cxa.leftCols(6) = drone_C();
      M.resize(9 + nz, 9 + nz);
      M << Phi_xa, Gamma, c.Gin_d * Cxa, c.Gc_d;
    }
    r.drone_radius.push_back(spectral_radius(M));
    r.spectral_radius = std::max(r.spectral_radius, r.drone_radius.back());
  }
  r.exact = system.dim() <= kExactSampledStates;
  if (r.exact)
    r.spectral_radius = radius_without_neutral_modes(
        sampled_transition(scenario, cert.graph, cert.design, system, T, TransitionExponential::structured), system.layout(), 0);
  return r;
}

double largest_stable_period(const Scenario& scenario, const NetworkCertificate& cert) {
  const ClosedLoopSystem system(scenario, cert.graph, cert.design, Coordinates::physical);
  auto stable = [&](double T) { return sampled_stability(scenario, cert, system, T).stable(); };
  double lo = 0.0, hi = 1e-4;
  while (stable(hi)) {
    lo = hi;
    hi *= 2.0;
    if (hi > 100.0) return std::numeric_limits<double>::infinity();
  }
  while (hi - lo > 1e-6 * hi) {
    const double mid = 0.5 * (lo + hi);
    (stable(mid) ? lo : hi) = mid;
  }
  return lo;
}

SampledLinearSystem sampled_system(const Scenario& scenario, const NetworkDesign& design,
                                   const ClosedLoopSystem& system, double T) {
  if (!(T > 0.0) || !std::isfinite(T)) throw std::invalid_argument("sampled_system: T must be positive");
  if (system.coordinates() != Coordinates::physical || system.controller() != Controller::robust)
    throw std::invalid_argument("sampled_system: the robust loop in physical coordinates is needed");
  const StateLayout& s = system.layout();
  const SparseMatrixCSR& A = system.A();
  const Index n = s.dim;
  const MatrixXd Pi = target_Pi(scenario.target.order);

  SampledLinearSystem out;
  out.period = T;
  std::vector<char> held(static_cast<std::size_t>(n), 0);
  std::vector<Eigen::Triplet<double, int>> D;
  auto add_row = [&](Index state) {
    held[static_cast<std::size_t>(state)] = 1;
    out.discrete.push_back(state);
    return static_cast<int>(out.discrete.size() - 1);
  };
  auto euler_rows = [&](Index off, Index size) {  // s(k+1) = s(k) + T f(s(k))
    for (Index r = off; r < off + size; ++r) {
      const int row = add_row(r);
      D.emplace_back(row, static_cast<int>(r), 1.0);
      for (SparseMatrixCSR::InnerIterator it(A, r); it; ++it) D.emplace_back(row, it.col(), T * it.value());
    }
  };
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const auto& o = s.drones[i];
    euler_rows(o.eta, 3);
    if (o.theta >= 0) euler_rows(o.theta, s.v0_dim);
    // z(k+1) = Gc_d z(k) + Gin_d ehat(k), ehat as (axis, column, value) triplets of ehat_map().
    std::vector<std::tuple<Index, Index, double>> ehat;
    const Index pos = o.theta < 0 ? o.x : o.eta;  // p_i (seer) or eta_i (blind)
    const Index tgt = o.theta < 0 ? s.v0 : o.theta;  // v0 (seer) or theta_i (blind)
    for (Index a = 0; a < 3; ++a) {
      ehat.emplace_back(a, pos + a, 1.0);
      for (Index c = 0; c < s.v0_dim; ++c)
        if (Pi(a, c) != 0.0) ehat.emplace_back(a, tgt + c, -Pi(a, c));
      for (Index c = 0; c < o.h_dim; ++c) {
        const double phi = scenario.drones[i].formation.phi(a, c);
        if (phi != 0.0) ehat.emplace_back(a, o.h + c, -phi);
      }
    }
    const DiscreteController c = discretise_controller(design.drones[i], T);
    for (Index r = 0; r < o.z_dim; ++r) {
      const int row = add_row(o.z + r);
      for (Index q = 0; q < o.z_dim; ++q)
        if (c.Gc_d(r, q) != 0.0) D.emplace_back(row, static_cast<int>(o.z + q), c.Gc_d(r, q));
      for (const auto& [a, col, v] : ehat) D.emplace_back(row, static_cast<int>(col), c.Gin_d(r, a) * v);
    }
  }
  out.update.resize(static_cast<Index>(out.discrete.size()), n);
  out.update.setFromTriplets(D.begin(), D.end());
  out.update.makeCompressed();

  std::vector<Eigen::Triplet<double, int>> H;
  H.reserve(static_cast<std::size_t>(A.nonZeros()));
  for (Index r = 0; r < n; ++r)
    if (!held[static_cast<std::size_t>(r)])
      for (SparseMatrixCSR::InnerIterator it(A, r); it; ++it) H.emplace_back(static_cast<int>(r), it.col(), it.value());
  out.hold.resize(n, n);
  out.hold.setFromTriplets(H.begin(), H.end());
  out.hold.makeCompressed();
  return out;
}

std::unique_ptr<Integrator> make_sampled_cvode_integrator(const Scenario& scenario, const NetworkDesign& design,
                                                          const ClosedLoopSystem& system, double T,
                                                          const CvodeOptions& options) {
  return make_sampled_cvode_integrator(sampled_system(scenario, design, system, T), options);
}

std::unique_ptr<Integrator> make_sampled_integrator(MatrixXd Ad, double T) {
  return std::make_unique<SampledIntegrator>(std::move(Ad), MatrixXd(), T);
}

std::unique_ptr<Integrator> make_sampled_integrator(MatrixXd Ad, MatrixXd hold, double T) {
  if (hold.size() != 0 && (hold.rows() != Ad.rows() || hold.cols() != Ad.cols()))
    throw std::invalid_argument("make_sampled_integrator: the hold generator must be the size of Ad");
  return std::make_unique<SampledIntegrator>(std::move(Ad), std::move(hold), T);
}

}  // namespace formpursuit
