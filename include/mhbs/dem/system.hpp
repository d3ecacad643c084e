// The DEM engine: disks in struct-of-arrays storage, a cell-list neighbour grid with a skin
// and lazy rebuild, pair and wall contact histories kept across rebuilds (sorted lists
// merged by key), velocity Verlet, servo walls. Forces are computed per contact and then
// gathered per particle in a fixed order, so results do not depend on the thread count.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "mhbs/dem/particles.hpp"
#include "mhbs/dem/walls.hpp"
#include "mhbs/models/contact.hpp"
#include "mhbs/models/hydrate.hpp"

namespace mhbs::dem {

/// Forces from outside the DEM (fluid drag and pressure gradient), added every step.
class ForceField {
 public:
  virtual ~ForceField() = default;
  virtual void add_forces(Particles& p, double t) = 0;
};

/// A methane-hydrate bond between two grains (model.md §3.6), in parallel with their
/// contact: F_n = F_n^p + F_n^b with F_n^b = K_n^b (u_n - u_n0) (tension allowed), incremental
/// F_s^b and M^b from the bonding instant. Broken bonds stay in the list with their mode.
struct Bond {
  uint32_t i = 0, j = 0;
  double B = 0;        ///< bond width [m]
  double h_min = 0;    ///< thickness at the centre line [m]
  double un0 = 0;      ///< overlap at bonding [m] (the bond is unstressed there)
  double Rtb = 0, Rcb = 0;       ///< tensile and compressive strength [N]
  double kn = 0, ks = 0, kr = 0; ///< [N/m], [N/m], [N m/rad]
  double fn = 0, fs = 0, m = 0;  ///< bond forces at the last evaluation [N], [N], [N m]
  uint8_t state = 0;   ///< 0 intact, else the models::BondFailure mode
  /// Width, strengths and stiffnesses from models::bond_params (at activation and while it dissociates).
  void set(const models::BondParams& p) {
    B = p.B; Rtb = p.Rtb; Rcb = p.Rcb; kn = p.kn; ks = p.ks; kr = p.kr;
  }
};

struct BondEvent {
  double t;            ///< [s]
  uint32_t bond, i, j;
  double x, y;         ///< mid-point [m]
  uint8_t mode;        ///< models::BondFailure
  double fn, fs, m;    ///< forces at failure
};

/// Candidate contacts within r_i + r_j + skin, sorted by (i, j), i < j, with history.
struct PairList {
  std::vector<uint32_t> i, j;
  std::vector<int32_t> bond;   ///< index into DemSystem::bonds, -1 if none
  std::vector<double> fs;      ///< tangential spring force on j along t = (-n_y, n_x) [N]
  std::vector<double> mr;      ///< rolling spring moment on i [N m]
  // Outputs of the last force evaluation:
  std::vector<double> fx, fy;  ///< total contact force on j [N] (on i: minus)
  std::vector<double> ti, tj;  ///< torque on i and on j [N m]
  std::vector<double> fn;      ///< normal force [N], 0 when not touching
  // Constants of each pair's grain contact, derived (not saved): DemSystem::pair_constants()
  std::vector<double> meff;    ///< reduced mass m_i m_j / (m_i + m_j) [kg]
  std::vector<double> cn;      ///< normal dashpot C_n = 2 zeta sqrt(m_eff K_n) [N s/m]
  std::vector<double> B;       ///< rolling contact width beta 2 r_i r_j / (r_i + r_j) [m]
  std::vector<double> ri, rj;  ///< the radii r_i, r_j [m] (contiguous for the vector lanes)
  size_t size() const { return i.size(); }
  void resize(size_t n);
};

/// Candidate particle-wall contacts, sorted by (wall, particle), with history.
struct WallPairs {
  std::vector<uint32_t> w, p;
  std::vector<double> fs, mr;
  std::vector<double> fx, fy, tq, fn;  ///< force and torque on the particle
  std::vector<double> nx, ny;          ///< contact normal (wall -> particle)
  std::vector<double> dist;            ///< centre to wall surface [m]
  size_t size() const { return w.size(); }
  void resize(size_t n);
};

struct DemStats {
  long rebuilds = 0;
  long contacts = 0;       ///< particle-particle contacts at the last force evaluation
  long wall_contacts = 0;
  long sliding = 0;        ///< contacts at the Coulomb limit
};

/// Wall time of the neighbour-list rebuilds by phase [s], summed since the system was made (a
/// measurement, not state: not saved in checkpoints). binning: the cell grid; search: the
/// candidate pairs from it, sorted; bonds: the intact bonds merged in; history: the springs
/// carried over (pairs and walls); walls: the grain-wall candidates; tables: the gather tables,
/// the pair constants and the reference positions.
struct RebuildTimes {
  double binning = 0, search = 0, bonds = 0, history = 0, walls = 0, tables = 0;
  double total() const { return binning + search + bonds + history + walls + tables; }
};

/// The spring that sets the critical step, against a pair's reduced mass m/2 (dt_c = 2 sqrt(m / 2 / k)):
/// a pair's max(k_n, rot k_s), and a wall's max(k_n, rot k_s) counted half, since the grain's whole
/// mass m moves against it. rot = 1 + m r^2 / I (3 for a disk); k in N/m, 0 for a spring absent.
double step_stiffness(double kn, double ks, double wall_kn, double wall_ks, double rot);

class DemSystem {
 public:
  Particles particles;
  std::vector<Wall> walls;
  models::ContactParams contact;
  models::ContactModel model = models::ContactModel::JiangRolling;
  double thickness = 1.0;      ///< out-of-plane thickness [m]
  double gx = 0, gy = 0;       ///< gravity [m/s^2]
  double dt = 1e-6;            ///< time step [s]
  double local_damping = 0.0;  ///< PFC non-viscous damping coefficient (preparation only)
  double skin = 0.0;           ///< neighbour skin [m]; 0 = 0.3 x the smallest radius
  double time = 0;             ///< [s]
  long steps = 0;
  ForceField* external = nullptr;
  /// Constant applied loads per particle [N] (surcharges, membrane forces); empty = none.
  std::vector<double> load_x, load_y;
  std::mt19937_64 rng{12345};  ///< the scene's random stream (saved in checkpoints)
  /// MH bonds (none unless activated) and how they fail.
  std::vector<Bond> bonds;
  models::EnvelopeReading envelope = models::EnvelopeReading::A;
  double rolling_length_factor = 1.0;  ///< moment arm of R_r = factor x B ("rolling_length")
  /// The bond failure test on the spring forces (model.md §3.6; default) or on springs and
  /// dashpots (dem.bonds.failure_forces).
  bool bond_failure_on_springs = true;
  std::vector<BondEvent> bond_events;  ///< breakages since the last take_bond_events()
  long intact_bonds() const;
  long broken_bonds(models::BondFailure mode) const;
  /// Broken bonds by [M]'s two-way label (the sign of F_n at failure for shear failures).
  long broken_bonds(models::ManuscriptLabel label) const;
  /// Walls forming a rectangular box: indices of left, right, bottom, top (-1 = none). When
  /// set, each wall's loaded length is the current distance between the two walls across it.
  std::array<int, 4> box{-1, -1, -1, -1};
  DemStats stats;
  RebuildTimes rebuild_times;

  /// Critical step 2 sqrt(m_eff/k_eff): lightest pair (m/2), stiffest spring including the
  /// rotational coupling of the tangential spring (k_s (1 + m r^2 / I)) and the walls
  /// (step_stiffness).
  double critical_timestep() const;
  /// One velocity-Verlet step (dissipative forces see the half-step velocity).
  void step();
  /// `count` steps, the same bits as `count` calls of step(): each step's closing half kick is
  /// done in one pass with the next step's opening kick and drift. Nothing outside may read or
  /// change the particles between the steps (the velocities are complete only at the end).
  void advance(long count);
  /// Rebuild lists and recompute forces at the next step (particles or walls were added or
  /// moved by hand). Not for a mere change of external fields: a recompute would apply the
  /// contact history increments of this step a second time.
  void invalidate_forces() { forces_valid_ = false; lists_valid_ = false; motion_fresh_ = false; }
  /// The external field changed (new fluid state): swap the old external forces (held in
  /// particles.ffx/ffy) for new ones, keeping the contact forces of this step.
  void refresh_external_forces();
  /// Throws SolverError naming the particle if a state is not finite.
  void check_finite() const;
  /// Throws SolverError naming the first particle outside the box walls (needs `box`).
  void check_contained() const;
  /// Whether particle k's centre lies in the box, within its radius of each wall (what
  /// check_contained requires); true without a box.
  bool inside_box(size_t k) const;

  const PairList& pairs() const { return pairs_; }
  PairList& pairs_mut() { return pairs_; }
  const WallPairs& wall_pairs() const { return wpairs_; }
  WallPairs& wall_pairs_mut() { return wpairs_; }
  /// Box size from the wall positions (needs `box`).
  double box_width() const;
  double box_height() const;
  /// Set the loaded lengths of the box walls from the current box size.
  void update_box_lengths();
  /// Coordination number 2 N_c / N (particle-particle contacts).
  double coordination_number() const;
  /// Kinetic energy [J] and the ratio mean |unbalanced force| / mean |contact force|.
  double kinetic_energy() const;
  double unbalanced_force_ratio() const;
  /// Bytes held by particle, contact and neighbour storage.
  size_t memory_bytes() const;
  /// After restoring a checkpoint: the saved forces are those of the saved state (they must
  /// not be recomputed, which would apply history increments twice); rebuild the lists.
  void mark_restored() { forces_valid_ = true; lists_valid_ = false; }
  /// Force the next step to rebuild the neighbour lists.
  void request_rebuild() { lists_valid_ = false; }
  /// Renumber the particles along rows of cells (better memory locality in the force loop);
  /// contact histories follow their particles. Returns old index -> new index.
  std::vector<uint32_t> spatial_sort();
  /// Set the friction of every existing and future contact (history kept; capped on next step).
  void set_friction(double mu) { contact.friction = mu; }

  // Checkpoint support: the neighbour reference state is part of the exact restart state.
  std::vector<double>& ref_x() { return ref_x_; }
  std::vector<double>& ref_y() { return ref_y_; }
  std::vector<double>& ref_wall() { return ref_wall_; }
  bool& lists_valid() { return lists_valid_; }

 private:
  void compute_forces();
  template <bool Rolling, bool Serial>
  void pair_forces();
  void wall_forces();
  void add_other_forces();  // walls, loads, external (fluid) forces, local damping: after the pair sums
  void rebuild_lists();
  void pair_constants();  // PairList::meff, cn, B for the current contact parameters
  void build_gather_tables();
  bool needs_rebuild(bool moved) const;
  bool serial_pair_pass() const;  // one thread, or too few pairs to share
  double rebuild_distance2() const;
  void servo_walls();
  void record_bond_events();

  PairList pairs_;
  WallPairs wpairs_;
  // Gather tables (CSR over particles). pairs_ is sorted by (i, j) with i < j, so particle k's
  // pairs in pair order are first those where it is j (jadj_[j_start_[k] .. j_start_[k+1]),
  // pair indices), then its own run as i (pairs i_start_[k] .. i_start_[k+1]).
  std::vector<uint32_t> i_start_, j_start_, jadj_;
  // Cell grid scratch
  std::vector<uint32_t> cell_start_, cell_items_;
  std::vector<double> ref_x_, ref_y_, ref_wall_;
  bool forces_valid_ = false;
  bool lists_valid_ = false;
  double mean_mass_ = 0.0;  // [kg], for the wall servo's dashpot gain; set by rebuild_lists()
  double constants_kn_ = -1, constants_zeta_ = -1, constants_beta_ = -1;  // what pair_constants() used
  double cutoff_skin_ = 0;
  std::vector<int> chunk_scratch_;  // per chunk of step()'s drift: a particle moved beyond the skin
  // {x, y, v_x, v_y} of each particle in one 32-byte record, for the serial pair pass's vector
  // loads. Written by the drift (motion_fresh_ until the next pair pass) or packed by the pass.
  std::vector<double> motion_;
  bool motion_fresh_ = false;
};

}  // namespace mhbs::dem
