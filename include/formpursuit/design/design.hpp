#pragma once
/// @file
/// Design: the per-drone controller synthesis (internal model, K_i by pole placement on the
/// augmented plant, L_i by observer placement) and the network-level estimator gain F.

#include <Eigen/Dense>
#include <cstddef>
#include <iterator>
#include <memory>
#include <vector>

#include "formpursuit/model/exosystem.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/design/internal_model.hpp"
#include "formpursuit/design/pole_placement.hpp"
#include "formpursuit/design/riccati.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// Drone model matrices of model.md section 1 for damping k:
/// A = [[0, 1], [0, -k]] kron I3, B = [[0], [1]] kron I3, C = [1, 0] kron I3.
Eigen::MatrixXd drone_A(double k);
Eigen::MatrixXd drone_B();
Eigen::MatrixXd drone_C();

/// Everything one drone's local IMC controller needs (model.md section 5).
struct DroneDesign {
  /// The drone designed (Drone::id). Drones with the same design inputs share one DroneDesign
  /// (DroneDesigns), which then carries the id of the first of them by index; a drone's own id
  /// is Scenario::drones[i].id.
  int id{0};
  VirtualLeader leader;      ///< Ups_i, Pi_i
  InternalModel imodel;      ///< q, m, g1, g2, G1, G2
  std::array<PoleList, 3> controller_poles;  ///< as dealt to x, y, z
  std::array<PoleList, 3> observer_poles;
  Eigen::MatrixXd K;         ///< 3 x (6 + 3m) = [K1, K2]
  Eigen::MatrixXd L;         ///< 6 x 3
  Eigen::MatrixXd A_nominal; ///< A_io (6 x 6)
  Eigen::MatrixXd Gc;        ///< (6+3m) square controller matrix of eq. 29
  Eigen::MatrixXd Gin;       ///< col(L, G2), (6+3m) x 3
  int controller_dim() const { return static_cast<int>(Gc.rows()); }
};

/// Designs drone `index` of the scenario.
/// @throws ScenarioError for pole lists of the wrong length (naming the count needed)
/// @throws DesignError if a placement is infeasible.
DroneDesign design_drone(const Scenario& scenario, std::size_t index);

/// The designs of a network's drones, indexed like Scenario::drones. Drones with the same
/// design inputs share one immutable DroneDesign: `drones[i]` is drone i's design, and a copy
/// of the container copies one pointer per drone, not the matrices (a DroneDesign of a
/// generated drone is about 7 kB; docs/performance.md section 15).
class DroneDesigns {
 public:
  using value_type = DroneDesign;
  using size_type = std::size_t;

  /// Iterates the drones' designs in drone order (a shared design once per drone using it).
  class const_iterator {
   public:
    using iterator_category = std::random_access_iterator_tag;
    using value_type = DroneDesign;
    using difference_type = std::ptrdiff_t;
    using pointer = const DroneDesign*;
    using reference = const DroneDesign&;
    const_iterator() = default;
    explicit const_iterator(std::vector<std::shared_ptr<const DroneDesign>>::const_iterator it) : it_(it) {}
    reference operator*() const { return **it_; }
    pointer operator->() const { return it_->get(); }
    reference operator[](difference_type k) const { return *it_[k]; }
    const_iterator& operator++() { ++it_; return *this; }
    const_iterator operator++(int) { const_iterator t = *this; ++it_; return t; }
    const_iterator& operator--() { --it_; return *this; }
    const_iterator operator--(int) { const_iterator t = *this; --it_; return t; }
    const_iterator& operator+=(difference_type k) { it_ += k; return *this; }
    const_iterator& operator-=(difference_type k) { it_ -= k; return *this; }
    friend const_iterator operator+(const_iterator a, difference_type k) { return a += k; }
    friend const_iterator operator+(difference_type k, const_iterator a) { return a += k; }
    friend const_iterator operator-(const_iterator a, difference_type k) { return a -= k; }
    friend difference_type operator-(const const_iterator& a, const const_iterator& b) { return a.it_ - b.it_; }
    friend bool operator==(const const_iterator& a, const const_iterator& b) { return a.it_ == b.it_; }
    friend auto operator<=>(const const_iterator& a, const const_iterator& b) { return a.it_ <=> b.it_; }

   private:
    std::vector<std::shared_ptr<const DroneDesign>>::const_iterator it_{};
  };
  using iterator = const_iterator;

  std::size_t size() const noexcept { return drones_.size(); }
  bool empty() const noexcept { return drones_.empty(); }
  const DroneDesign& operator[](std::size_t i) const { return *drones_[i]; }
  /// @throws std::out_of_range for i >= size().
  const DroneDesign& at(std::size_t i) const { return *drones_.at(i); }
  const DroneDesign& front() const { return *drones_.front(); }
  const DroneDesign& back() const { return *drones_.back(); }
  const_iterator begin() const { return const_iterator(drones_.begin()); }
  const_iterator end() const { return const_iterator(drones_.end()); }
  void reserve(std::size_t n) { drones_.reserve(n); }
  /// Appends a drone with a design of its own.
  void push_back(DroneDesign design) { drones_.push_back(std::make_shared<const DroneDesign>(std::move(design))); }
  /// Appends a drone that shares drone `index`'s design (the same object).
  /// @throws std::out_of_range for index >= size().
  void push_shared(std::size_t index) { drones_.push_back(drones_.at(index)); }
  /// Drone i's design as a shared handle (the same object for drones that share it).
  const std::shared_ptr<const DroneDesign>& shared(std::size_t i) const { return drones_.at(i); }

 private:
  std::vector<std::shared_ptr<const DroneDesign>> drones_;
};

/// The whole network's design: the Riccati solution and every drone's design (one object per
/// distinct input set, shared by the drones that have it).
struct NetworkDesign {
  RiccatiSolution riccati;
  DroneDesigns drones;              ///< indexed like Scenario::drones
  std::size_t distinct_designs{0};  ///< design_drone calls made (one per distinct input set)
};

/// Designs every drone. design_drone runs once per distinct set of the inputs it reads (k_i*,
/// the target order, Phi_i, phi_i and the pole lists of the drone's design block, compared
/// bit for bit, no tolerance; not w_i): the other drones share that design (the same object,
/// whose id is the first such drone's), which is bit-identical to designing them separately
/// but for the id.
/// @throws ScenarioError, DesignError as design_drone, for the first drone (by index) that
///         fails; ScenarioError if an initial.z entry has the wrong length.
NetworkDesign design_network(const Scenario& scenario);

}  // namespace formpursuit
