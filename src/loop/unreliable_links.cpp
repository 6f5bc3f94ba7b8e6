#include "formpursuit/loop/unreliable_links.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/rng.hpp"
#include "formpursuit/design/design.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/model/exosystem.hpp"
#include "formpursuit/numerics/spectral.hpp"
#include "loop/held_flow.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

void require_physical_robust(const ClosedLoopSystem& system, const char* who) {
  if (system.coordinates() != Coordinates::physical || system.controller() != Controller::robust)
    throw std::invalid_argument(std::string(who) + ": the robust loop in physical coordinates is needed");
}

/// One edge as the estimators use it: j -> i with weight a (drone indices).
struct Link {
  std::size_t from{0}, to{0};
  double weight{0.0};
};

std::vector<Link> links_of(const Scenario& scenario) {
  std::vector<Link> out;
  for (const Edge& e : scenario.edges)
    out.push_back({static_cast<std::size_t>(scenario.index_of(e.from)), static_cast<std::size_t>(scenario.index_of(e.to)),
                   e.weight});
  return out;
}

/// A message m_j(k) = (eta_j(k), rhat_j(k)).
struct Message {
  Vector3d eta{Vector3d::Zero()};
  Vector3d rhat{Vector3d::Zero()};
};

/// The sampled loop with per-sample losses, delays and noise (see the header).
class UnreliableSampledIntegrator final : public Integrator {
 public:
  UnreliableSampledIntegrator(const Scenario& scenario, const NetworkDesign& design, const ClosedLoopSystem& system,
                              double T, const LinkSettings& links, const NoiseSettings& noise,
                              std::vector<SaturationChannel> saturation)
      : layout_(system.layout()),
        Ad_(sampled_transition(scenario, GraphAnalysis{}, design, system, T)),
        hold_(sampled_hold_generator(system)),
        flow_(hold_, T),
        T_(T),
        links_(links),
        noise_(noise),
        edges_(links_of(scenario)),
        Pi_(target_Pi(scenario.target.order)),
        F_(design.riccati.F),
        mu_eta_(scenario.gains.mu_eta),
        mu_theta_(scenario.gains.mu_theta),
        saturation_(std::move(saturation)) {
    for (const auto& o : layout_.drones) blind_.push_back(o.theta >= 0);
    for (std::size_t i = 0; i < layout_.drones.size(); ++i)
      Gin_d_.push_back(blind_[i] ? MatrixXd() : discretise_controller(design.drones[i], T).Gin_d);
    if (!saturation_.empty()) prepare_saturation();
  }

  IntegrationResult integrate(const Eigen::Ref<const VectorXd>& x0, const std::vector<double>& times,
                              const Observer& observer) override {
    if (x0.size() != Ad_.rows()) throw std::invalid_argument("sampled integrator (links): state size mismatch");
    IntegrationResult r;
    flow_.clear();
    const std::size_t N = layout_.drones.size();
    const long d = links_.delay_samples;
    history_.assign(N, std::vector<Message>(static_cast<std::size_t>(d + 1)));
    held_.assign(edges_.size(), Message{});
    VectorXd x = x0, next(x.size()), between(x.size());
    double anchor = times.empty() ? 0.0 : times.front();
    long done = 0;    // samples applied since the anchor
    long k_abs = 0;   // samples applied since times[0]: the realisation's index k
    for (std::size_t q = 0; q < times.size(); ++q) {
      const VectorXd* out = &x;
      if (q > 0) {
        if (!(times[q] > times[q - 1])) throw std::invalid_argument("sampled integrator: output times must be increasing");
        const SamplePosition p = sample_position(times[q], anchor, T_);
        for (long j = done; j < p.samples; ++j) {
          step(x, next, static_cast<std::uint64_t>(k_abs));
          x.swap(next);
          ++k_abs;
        }
        r.stats.steps += std::max(0L, p.samples - done);
        done = std::max(done, p.samples);
        if (p.tau == 0.0) {
          anchor = times[q];
          done = 0;
        } else {
          flow_.apply(p.tau, x, between, r.stats);
          // The held, clipped input acts from the sample on: the flow's share up to kT + tau.
          if (!saturation_.empty() && clip_deficit(x)) between.noalias() += partial_gamma(p.tau) * deficit_;
          out = &between;
        }
      }
      r.outputs = q + 1;
      if (!observer(q, times[q], *out)) { r.stopped_early = true; break; }
    }
    r.stats.expm_evaluations += 1;
    r.stats.last_step = T_;
    return r;
  }
  std::string name() const override { return "sampled-exact-links"; }

 private:
  Vector3d p(const VectorXd& x, std::size_t i) const { return x.segment<3>(layout_.drones[i].x); }
  Vector3d eta(const VectorXd& x, std::size_t i) const { return x.segment<3>(layout_.drones[i].eta); }
  Vector3d r0(const VectorXd& x) const { return Pi_ * x.segment(layout_.v0, layout_.v0_dim); }
  /// rhat_j without noise (the lossless Ad's): Pi theta_j (blind), eta_j - (p_j - r0) (seer).
  Vector3d rhat(const VectorXd& x, std::size_t j) const {
    const auto& o = layout_.drones[j];
    if (blind_[j]) return Pi_ * x.segment(o.theta, layout_.v0_dim);
    return eta(x, j) - (p(x, j) - r0(x));
  }

  /// next = s(k+1) from x = s(k): Ad x, plus the realised-minus-nominal terms of sample k.
  void step(const VectorXd& x, VectorXd& next, std::uint64_t k) {
    next.noalias() = Ad_ * x;
    const std::size_t N = layout_.drones.size();
    const long d = links_.delay_samples;
    const bool noisy_p = noise_.sigma_p > 0.0, noisy_v = noise_.sigma_v > 0.0;
    // Seers' noisy target measurements of this sample: in their messages and their own ehat.
    std::vector<Vector3d> seer_noise(N, Vector3d::Zero());
    if (noisy_p)
      for (std::size_t i = 0; i < N; ++i)
        if (!blind_[i]) seer_noise[i] = noise_.sigma_p * noise_normal3(noise_.seed, k, seer_noise_stream(edges_.size(), i));
    const std::size_t slot = static_cast<std::size_t>(k % static_cast<std::uint64_t>(d + 1));
    for (std::size_t j = 0; j < N; ++j) history_[j][slot] = Message{eta(x, j), rhat(x, j) - seer_noise[j]};
    if (k == 0)
      for (std::size_t e = 0; e < edges_.size(); ++e) held_[e] = history_[edges_[e].from][0];
    // The message sent at k - d (k = 0 while k - d < 0) sits in slot max(0, k - d) mod (d + 1).
    const std::uint64_t sent = k >= static_cast<std::uint64_t>(d) ? k - static_cast<std::uint64_t>(d) : 0;
    const std::size_t sent_slot = static_cast<std::size_t>(sent % static_cast<std::uint64_t>(d + 1));

    for (std::size_t e = 0; e < edges_.size(); ++e) {
      const Link& l = edges_[e];
      const bool lost = links_.loss > 0.0 && link_lost(links_, k, e);
      Vector3d n_e = Vector3d::Zero();
      if (noisy_p) n_e = noise_.sigma_p * noise_normal3(noise_.seed, k, link_noise_stream(e));
      const auto& oi = layout_.drones[l.to];
      const Message* used = nullptr;
      if (!lost) {
        used = &history_[l.from][sent_slot];
        if (links_.policy == LossPolicy::hold) held_[e] = *used;
      } else if (links_.policy == LossPolicy::hold) {
        used = &held_[e];
      }
      const double ce = T_ * mu_eta_ * l.weight, ct = T_ * mu_theta_ * l.weight;
      if (used == nullptr) {  // omit: j's term leaves both of i's sums
        next.segment<3>(oi.eta) -= ce * (eta(x, l.from) - eta(x, l.to) - (p(x, l.from) - p(x, l.to)));
        if (blind_[l.to])
          next.segment(oi.theta, layout_.v0_dim) -=
              ct * F_ * (rhat(x, l.from) - Pi_ * x.segment(oi.theta, layout_.v0_dim));
        continue;
      }
      // Delivered (or held): the message replaces j's current values; nothing to add when it
      // is the current, noiseless one (d = 0, no loss, no noise: the lossless run bit for bit).
      const bool current = d == 0 && !lost && !noisy_p;
      if (current) continue;
      next.segment<3>(oi.eta) += ce * ((used->eta - eta(x, l.from)) - n_e);
      if (blind_[l.to]) next.segment(oi.theta, layout_.v0_dim) += ct * F_ * (used->rhat - rhat(x, l.from));
    }
    for (std::size_t i = 0; i < N; ++i) {
      const auto& o = layout_.drones[i];
      if (noisy_v)
        next.segment<3>(o.eta) +=
            T_ * noise_.sigma_v * noise_normal3(noise_.seed, k, velocity_noise_stream(edges_.size(), N, i));
      if (noisy_p && !blind_[i]) next.segment(o.z, o.z_dim) += Gin_d_[i] * seer_noise[i];  // ehat_i = e_i + n_i
    }
    // The clipped held input of sample k: Gamma(T) (flow) plus the update's jumps, per channel
    // that clips (none clips: nothing is added, the unlimited run bit for bit).
    if (!saturation_.empty() && clip_deficit(x)) next.noalias() += clip_map_ * deficit_;
  }

  /// The flow input Bf (the channels' entries at continuous states, n x c), the jumps J (at the
  /// discrete states eta_i, theta_i, z_i) and clip_map_ = Gamma(T) + J, Gamma(tau) =
  /// int_0^tau expm(hold s) ds Bf read off expm([[hold, Bf], [0, 0]] tau).
  void prepare_saturation() {
    const Index n = Ad_.rows(), c = static_cast<Index>(saturation_.size());
    std::vector<char>& discrete = discrete_;
    discrete.assign(static_cast<std::size_t>(n), 0);
    for (const auto& o : layout_.drones) {
      for (Index r = 0; r < 3; ++r) discrete[static_cast<std::size_t>(o.eta + r)] = 1;
      if (o.theta >= 0)
        for (Index r = 0; r < layout_.v0_dim; ++r) discrete[static_cast<std::size_t>(o.theta + r)] = 1;
      for (Index r = 0; r < o.z_dim; ++r) discrete[static_cast<std::size_t>(o.z + r)] = 1;
    }
    flow_input_ = MatrixXd::Zero(n, c);
    MatrixXd jumps = MatrixXd::Zero(n, c);
    for (Index q = 0; q < c; ++q)
      for (const auto& [j, b] : saturation_[static_cast<std::size_t>(q)].input) {
        if (j < 0 || j >= n) throw std::invalid_argument("sampled integrator (links): a saturation input index is out of range");
        (discrete[static_cast<std::size_t>(j)] ? jumps : flow_input_)(j, q) += b;
      }
    for (const SaturationChannel& ch : saturation_)
      for (const auto& [j, g] : ch.gain)
        if (j < 0 || j >= n || !discrete[static_cast<std::size_t>(j)])
          throw std::invalid_argument("sampled integrator (links): a saturated input must read discrete states only");
    clip_map_ = flow_gamma(T_) + jumps;
    deficit_ = VectorXd::Zero(c);
  }

  /// int_0^tau expm(hold s) ds Bf. Its discrete rows are 0 in exact arithmetic (hold's rows and
  /// Bf's entries there are); they are set to 0 so that the held states stay exactly held.
  MatrixXd flow_gamma(double tau) const {
    const Index n = hold_.rows(), c = flow_input_.cols();
    MatrixXd M = MatrixXd::Zero(n + c, n + c);
    M.topLeftCorner(n, n) = hold_ * tau;
    M.topRightCorner(n, c) = flow_input_ * tau;
    MatrixXd G = M.exp().topRightCorner(n, c);
    for (Index r = 0; r < n; ++r)
      if (discrete_[static_cast<std::size_t>(r)]) G.row(r).setZero();
    return G;
  }

  /// deficit_ = sat(u) - u per channel at the sampled state x (u = g . x, held over the
  /// period); true if some channel clips.
  bool clip_deficit(const VectorXd& x) {
    bool any = false;
    for (std::size_t q = 0; q < saturation_.size(); ++q) {
      const SaturationChannel& ch = saturation_[q];
      double u = 0.0;
      for (const auto& [j, g] : ch.gain) u += g * x(j);
      const double clipped = std::max(-ch.limit, std::min(ch.limit, u));
      deficit_(static_cast<Index>(q)) = clipped - u;
      any = any || clipped != u;
    }
    return any;
  }

  /// Gamma(tau) for an output between samples, cached per distinct tau like the flow's blocks.
  const MatrixXd& partial_gamma(double tau) {
    for (const auto& [tc, G] : gamma_cache_)
      if (std::abs(tau - tc) <= 1e-12 * T_) return G;
    if (gamma_cache_.size() >= 64) gamma_cache_.clear();  // bounded: n x c each
    gamma_cache_.emplace_back(tau, flow_gamma(tau));
    return gamma_cache_.back().second;
  }

  StateLayout layout_;
  MatrixXd Ad_, hold_;
  detail::HeldFlow flow_;  ///< the rows between samples, as the lossless integrator's
  double T_;
  LinkSettings links_;
  NoiseSettings noise_;
  std::vector<Link> edges_;
  MatrixXd Pi_, F_;
  double mu_eta_, mu_theta_;
  std::vector<bool> blind_;
  std::vector<MatrixXd> Gin_d_;
  std::vector<std::vector<Message>> history_;  ///< per drone, slot k mod (d + 1)
  std::vector<Message> held_;                  ///< per edge, the last delivered message (hold)
  std::vector<SaturationChannel> saturation_;  ///< the clipped held inputs (sampled_saturation_channels)
  std::vector<char> discrete_;  ///< per state: eta_i, theta_i or z_i (held between samples)
  MatrixXd flow_input_, clip_map_;
  VectorXd deficit_;
  std::vector<std::pair<double, MatrixXd>> gamma_cache_;
};

}  // namespace

bool link_lost(const LinkSettings& links, std::uint64_t k, std::size_t edge) {
  return counter_uniform(links.seed, k, 1 + static_cast<std::uint64_t>(edge), 0) < links.loss;
}

std::uint64_t link_noise_stream(std::size_t edge) { return 1 + static_cast<std::uint64_t>(edge); }
std::uint64_t seer_noise_stream(std::size_t edges, std::size_t drone) {
  return 1 + static_cast<std::uint64_t>(edges) + static_cast<std::uint64_t>(drone);
}
std::uint64_t velocity_noise_stream(std::size_t edges, std::size_t drones, std::size_t drone) {
  return 1 + static_cast<std::uint64_t>(edges) + static_cast<std::uint64_t>(drones) + static_cast<std::uint64_t>(drone);
}

Vector3d noise_normal3(std::uint64_t seed, std::uint64_t k, std::uint64_t stream) {
  Vector3d z;
  for (int a = 0; a < 3; ++a)
    z(a) = box_muller(counter_uniform(seed, k, stream, 2 * static_cast<std::uint64_t>(a)),
                      counter_uniform(seed, k, stream, 2 * static_cast<std::uint64_t>(a) + 1));
  return z;
}

std::unique_ptr<Integrator> make_unreliable_sampled_integrator(const Scenario& scenario, const NetworkDesign& design,
                                                               const ClosedLoopSystem& system, double T,
                                                               const LinkSettings& links, const NoiseSettings& noise,
                                                               std::vector<SaturationChannel> saturation) {
  require_physical_robust(system, "make_unreliable_sampled_integrator");
  if (links.delay_samples < 0) throw std::invalid_argument("make_unreliable_sampled_integrator: delay must be >= 0");
  for (const SaturationChannel& c : saturation)
    if (!(std::isfinite(c.limit) && c.limit > 0.0))
      throw std::invalid_argument("make_unreliable_sampled_integrator: a saturation limit must be positive and finite");
  return std::make_unique<UnreliableSampledIntegrator>(scenario, design, system, T, links, noise, std::move(saturation));
}

MatrixXd delayed_sampled_transition(const Scenario& scenario, const NetworkDesign& design, const ClosedLoopSystem& system,
                                    double T, long d) {
  require_physical_robust(system, "delayed_sampled_transition");
  if (d < 0) throw std::invalid_argument("delayed_sampled_transition: d must be >= 0");
  const MatrixXd Ad = sampled_transition(scenario, GraphAnalysis{}, design, system, T);
  if (d == 0) return Ad;
  const StateLayout& s = system.layout();
  const Index n = s.dim, N = static_cast<Index>(s.drones.size()), m = 6 * N;
  const MatrixXd Pi = target_Pi(scenario.target.order);
  const MatrixXd& F = design.riccati.F;
  // Mmap: the messages m(k) = Mmap s(k); C: how a message enters the estimators' rows.
  MatrixXd Mmap = MatrixXd::Zero(m, n), C = MatrixXd::Zero(n, m);
  for (Index j = 0; j < N; ++j) {
    const auto& o = s.drones[static_cast<std::size_t>(j)];
    Mmap.block(6 * j, o.eta, 3, 3).setIdentity();
    if (o.theta >= 0) {
      Mmap.block(6 * j + 3, o.theta, 3, s.v0_dim) = Pi;
    } else {  // rhat_j = eta_j - (p_j - r0)
      Mmap.block(6 * j + 3, o.eta, 3, 3).setIdentity();
      Mmap.block(6 * j + 3, o.x, 3, 3) = -Eigen::Matrix3d::Identity();
      Mmap.block(6 * j + 3, s.v0, 3, s.v0_dim) = Pi;
    }
  }
  for (const Link& l : links_of(scenario)) {
    const auto& oi = s.drones[l.to];
    const Index j = static_cast<Index>(l.from);
    C.block(oi.eta, 6 * j, 3, 3) += T * scenario.gains.mu_eta * l.weight * Eigen::Matrix3d::Identity();
    if (oi.theta >= 0) C.block(oi.theta, 6 * j + 3, s.v0_dim, 3) += T * scenario.gains.mu_theta * l.weight * F;
  }
  // s(k+1) = Ad s(k) + C (m(k-d) - m(k));  b_1(k+1) = m(k), b_l(k+1) = b_{l-1}(k).
  const Index dim = n + m * d;
  MatrixXd M = MatrixXd::Zero(dim, dim);
  M.topLeftCorner(n, n) = Ad - C * Mmap;
  M.block(0, n + m * (d - 1), n, m) = C;
  M.block(n, 0, m, n) = Mmap;
  for (Index l = 1; l < d; ++l) M.block(n + m * l, n + m * (l - 1), m, m).setIdentity();
  return M;
}

double delayed_sampled_radius(const Scenario& scenario, const NetworkDesign& design, const ClosedLoopSystem& system,
                              double T, long d) {
  return radius_without_neutral_modes(delayed_sampled_transition(scenario, design, system, T, d), system.layout(), d);
}

DelayMargin delay_margin(const Scenario& scenario, const NetworkCertificate& cert, double T, long d,
                         Eigen::Index dense_limit) {
  const ClosedLoopSystem system(scenario, cert.graph, cert.design, Coordinates::physical);
  DelayMargin r;
  r.T = T;
  r.delay_samples = d;
  r.acyclic = std::all_of(cert.graph.components.begin(), cert.graph.components.end(),
                          [](const std::vector<int>& c) { return c.size() == 1; });
  const Index n = system.dim(), m = 6 * static_cast<Index>(scenario.drones.size());
  r.search_limit = static_cast<long>(std::max<Index>(0, (dense_limit - n) / m));
  const auto rho = [&](long dd) { return delayed_sampled_radius(scenario, cert.design, system, T, dd); };
  r.radius_undelayed = rho(0);
  if (r.acyclic) {
    // Block triangular by structure: every d has rho(T, 0); the scenario's d only if the
    // lifted matrix is within the dense limit (it equals rho(T, 0) then, up to rounding).
    r.radius = d == 0 || n + m * d > dense_limit ? r.radius_undelayed : rho(d);
    if (r.radius_undelayed >= 1.0) r.d_max = -1;
    return r;
  }
  if (n + m * d > dense_limit)
    throw UsageError("links.delay_samples " + std::to_string(d) + ": the delayed loop has " + std::to_string(n + m * d) +
                     " states with its message buffers (dense limit " + std::to_string(dense_limit) + ")");
  r.radius = rho(d);
  if (r.radius_undelayed >= 1.0) {
    r.d_max = -1;
    return r;
  }
  // Doubling until unstable, then bisection on the last bracket (a crossing of rho = 1).
  long lo = 0, hi = 1;
  while (true) {
    if (hi > r.search_limit) {
      if (lo == r.search_limit || !(rho(r.search_limit) >= 1.0)) {
        r.search_exhausted = true;
        return r;
      }
      hi = r.search_limit;
      break;
    }
    if (rho(hi) >= 1.0) break;
    lo = hi;
    hi *= 2;
  }
  while (hi - lo > 1) {
    const long mid = lo + (hi - lo) / 2;
    (rho(mid) < 1.0 ? lo : hi) = mid;
  }
  r.d_max = lo;
  return r;
}

}  // namespace formpursuit
