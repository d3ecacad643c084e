#include "mhbs/tools/bench.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sys/resource.h>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/core/files.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/core/parallel.hpp"
#include "mhbs/dem/bonds.hpp"
#include "mhbs/dem/psd.hpp"
#include "mhbs/dem/sample.hpp"
#include "mhbs/core/simd.hpp"
#include "mhbs/io/output.hpp"
#include "mhbs/scenes/scene.hpp"

namespace mhbs::tools {
namespace {

// The PSD used for the manuscript's sample (its Fig. 9 is not legible): d50 = 7.6 mm, Cu = 1.3.
dem::Psd manuscript_psd() {
  return dem::Psd{{5.9e-3, 6.2e-3, 7.6e-3, 8.06e-3, 9.8e-3}, {0.0, 0.10, 0.50, 0.60, 1.0}};
}

long peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss * 1024L;
}

void write_lammps(const dem::DemSystem& s, const std::string& dir, const std::string& workload, long steps, double wall_speed) {
  std::filesystem::create_directories(dir);
  const auto& p = s.particles;
  const double W = s.box_width();
  double ymax = 0;
  for (size_t k = 0; k < p.size(); ++k) ymax = std::max(ymax, p.y[k] + p.r[k]);
  std::string d = "mhbs bench dem: " + workload + " state\n\n" + std::to_string(p.size()) + " atoms\n1 atom types\n\n";
  d += fmt::format("0 {:.10g} xlo xhi\n0 {:.10g} ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n", W, ymax + 0.05);
  for (size_t k = 0; k < p.size(); ++k) {
    // LAMMPS 2d discs: density entered as mass / (4/3 pi r^3) so the mass equals ours.
    const double rho3 = p.mass[k] / (4.0 / 3.0 * M_PI * p.r[k] * p.r[k] * p.r[k]);
    d += fmt::format("{} 1 {:.12g} {:.12g} {:.12g} {:.12g} 0\n", k + 1, 2 * p.r[k], rho3, p.x[k], p.y[k]);
  }
  // and the state's velocities, so both codes start from the same motion
  d += "\nVelocities\n\n";
  for (size_t k = 0; k < p.size(); ++k)
    d += fmt::format("{} {:.12g} {:.12g} 0 0 0 {:.12g}\n", k + 1, p.vx[k], p.vy[k], p.omega[k]);
  write_file_atomic(dir + "/bench.data", d);
  const double ytop = ymax;
  std::string in;
  in += "# LAMMPS input for the mhbs DEM benchmark workload (same particles, stiffness, friction, dt)\n";
  in += "units si\ndimension 2\natom_style sphere\nboundary f f p\ncomm_modify vel yes\nnewton off\n";
  in += "read_data bench.data\n";
  in += "neighbor " + fmt::format("{:.6g}", 0.3 * 2.8e-3) + " bin\nneigh_modify delay 0 every 1 check yes\n";
  // Hooke with history: kn, kt, gamma_n, gamma_t, mu, dampflag. gamma_n = 2 zeta sqrt(kn/m_eff)
  // gives the same normal dashpot as ours (zeta = 5 %) for a pair of mean grains.
  double mmean = 0;
  for (double m : p.mass) mmean += m;
  mmean /= static_cast<double>(p.size());
  const double gn = 2.0 * s.contact.damping_ratio * std::sqrt(s.contact.kn / (0.5 * mmean));
  in += fmt::format("pair_style gran/hooke/history {:.6g} {:.6g} {:.6g} {:.6g} {:.3g} 1\npair_coeff * *\n", s.contact.kn,
               s.contact.ks, gn, 0.5 * gn, s.contact.friction);
  in += "fix integ all nve/sphere disc\nfix grav all gravity 9.81 vector 0 -1 0\nfix 2d all enforce2d\n";
  // The walls as ours: frictionless, with the normal dashpot of zeta = 5 % against one mean grain
  // (a wall has no mass: m_eff = m).
  const double gw = 2.0 * s.contact.damping_ratio * std::sqrt(s.contact.kn / mmean);
  const std::string wall = fmt::format("hooke/history {:.6g} {:.6g} {:.6g} {:.6g} 0 1", s.contact.kn, s.contact.ks, gw, 0.5 * gw);
  in += fmt::format("fix walls all wall/gran {} xplane 0 {:.10g}\n", wall, W);
  in += fmt::format("fix bottom all wall/gran {} yplane 0 NULL\n", wall);
  in += fmt::format("variable ylid equal -{:.6g}*time\n", wall_speed);
  in += fmt::format("region lid block INF INF {:.10g} {:.10g} INF INF units box move NULL v_ylid NULL\n", ytop, ytop + 0.1);
  in += fmt::format("fix top all wall/gran/region {} region lid\n", wall);
  // the atom count in every thermo line: a lost grain shows (and LAMMPS stops on it)
  in += "thermo_style custom step atoms ke\nthermo_modify lost error\n";
  in += fmt::format("timestep {:.10g}\nthermo 5000\nrun {}\n", s.dt, steps);
  write_file_atomic(dir + "/in.bench", in);
}

// The benchmark state: o.particles disks of the manuscript's PSD settled in a column of the same
// height at every size, the top wall just above the highest grain and moving down at wall_speed.
struct SettledState {
  dem::DemSystem s;
  long settle_steps = 0;
  double settle_wall_s = 0;
  double coordination0 = 0, ke0 = 0, ke0_translation = 0;  // after the settling [J]
  double ufr0 = 0, height = 0;  // the unbalanced force ratio, the column's height [m]
};

constexpr double kBenchWallSpeed = 0.05;  // [m/s]
// Settled means a kinetic energy per grain below this [J]: a 7.6 mm grain at 1.3 cm/s, a quarter
// of the top wall's speed (1.5e-4 J per grain at 5 cm/s), so the timed steps start from a state
// at rest against the motion they time, at every size, not from a column still falling.
constexpr double kSettledKePerGrain = 1e-5;
constexpr double kSettledForceRatio = 1e-2;  // mean |net force| / mean |contact force|
constexpr long kMaxSettleSteps = 2000000;

// o.particles disks of the manuscript's PSD on a hexagonal lattice of spacing `spacing` x the
// largest diameter, in a box 400 mm wide at 6 000 disks and widened as N, so the column has the
// same height at every size (settled: 0.82-0.84 m) and each grain the same overburden (a box widened as
// sqrt(N) doubles the height at 24 000 disks: a looser, more mobile state after the same settle,
// and 4x the settle steps), at rest; dt = 0.2 of the critical step.
void lattice_state(dem::DemSystem& s, const BenchDemOptions& o, double spacing) {
  s.rng.seed(o.seed);
  s.contact = models::ContactParams{};  // Kn 6e7, Ks 4e7, mu 0.5, beta 0.5, zeta 0.05
  const dem::Psd psd = manuscript_psd();
  auto d = dem::sample_diameters(psd, static_cast<size_t>(o.particles), s.rng);
  const double W = 0.4 * static_cast<double>(o.particles) / 6000.0, dmax = psd.diameter.back(),
               a = spacing * dmax;
  const int per_row = static_cast<int>(W / a - 0.5);
  const int rows = static_cast<int>((o.particles + per_row - 1) / per_row);
  const double H = (rows + 2) * a * std::sqrt(0.75) + a;
  dem::Wall proto;
  proto.friction = 0.0;
  proto.damping_ratio = 0.05;
  dem::add_box(s, 0, 0, W, H, proto, 0.1 * W);
  for (long k = 0; k < o.particles; ++k) {
    const int i = static_cast<int>(k % per_row), j = static_cast<int>(k / per_row);
    const double x = 0.5 * a + i * a + (j % 2) * 0.5 * a, y = 0.5 * a + j * a * std::sqrt(0.75);
    s.particles.add(x, y, 0.5 * d[static_cast<size_t>(k)], 2600, 1.0, dem::VolumeModel::Disk);
  }
  s.dt = 0.2 * s.critical_timestep();
}

SettledState settled_state(const BenchDemOptions& o) {
  SettledState st;
  dem::DemSystem& s = st.s;
  // Dense start: the lattice at the largest diameter, then settle.
  lattice_state(s, o, 1.01);
  // Settle (untimed, reported apart): 30 000 steps at 10 g, then at 1 g, both with strong viscous
  // contact damping (zeta = 0.5) and no local damping, at least 10 000 steps and on in blocks of
  // 5 000 until the kinetic energy per grain is below kSettledKePerGrain and the unbalanced force
  // ratio below kSettledForceRatio. Not with local damping: it holds a column up to 70 % out of
  // balance at little kinetic energy (6 000 disks: ratio 0.07 at 1e-7 J per grain), and once it is
  // off the column springs out of its 10 g compression and bounces through the timed steps
  // (contacts per grain 3.0 at the first timed step, 0.2 after 2 500).
  const auto t0 = std::chrono::steady_clock::now();
  s.contact.damping_ratio = 0.5;
  s.gy = -98.1;
  s.advance(30000);
  s.gy = -9.81;
  s.advance(10000);
  st.settle_steps = 40000;
  const double n = static_cast<double>(s.particles.size());
  while (s.kinetic_energy() / n > kSettledKePerGrain || s.unbalanced_force_ratio() > kSettledForceRatio) {
    if (st.settle_steps >= kMaxSettleSteps)
      throw SolverError(fmt::format("bench dem: {} disks not settled after {} steps (kinetic energy {:.3g} J per grain, "
                                    "unbalanced force ratio {:.3g}; the benchmark starts below {:.3g} J and {:.3g})",
                                    o.particles, st.settle_steps, s.kinetic_energy() / n, s.unbalanced_force_ratio(),
                                    kSettledKePerGrain, kSettledForceRatio));
    s.advance(5000);
    st.settle_steps += 5000;
    if (st.settle_steps % 50000 == 0)
      log::info(fmt::format("bench dem: settling {} disks: {} steps, kinetic energy {:.3g} J per grain, unbalanced "
                            "force ratio {:.3g}", o.particles, st.settle_steps, s.kinetic_energy() / n,
                            s.unbalanced_force_ratio()));
  }
  st.settle_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.contact.damping_ratio = 0.05;
  st.coordination0 = s.coordination_number();
  st.ufr0 = s.unbalanced_force_ratio();
  st.ke0 = s.kinetic_energy();
  for (size_t k = 0; k < s.particles.size(); ++k)
    st.ke0_translation += 0.5 * s.particles.mass[k] * (s.particles.vx[k] * s.particles.vx[k] + s.particles.vy[k] * s.particles.vy[k]);
  double ytop = 0;
  for (size_t k = 0; k < s.particles.size(); ++k) ytop = std::max(ytop, s.particles.y[k] + s.particles.r[k]);
  st.height = ytop;
  auto& top = s.walls[static_cast<size_t>(s.box[3])];
  top.y0 = top.y1 = ytop;
  top.vy = -kBenchWallSpeed;
  s.invalidate_forces();
  return st;
}

// The rebuild-heavy workload: the lattice at 1.5 x the largest diameter, at rest, falling under
// 1 g onto the floor through the timed steps (lists rebuilt every few steps); nothing settled
// first, the lid fixed at the top.
SettledState deposition_state(const BenchDemOptions& o) {
  SettledState st;
  lattice_state(st.s, o, 1.5);
  st.s.gy = -9.81;
  return st;
}

// Intact bonds across a gap: with the touching pairs, the interactions of one step (a bonded
// pair is evaluated in full whether or not the grains touch).
long gapped_bonds(const dem::DemSystem& sys) {
  const auto& pl = sys.pairs();
  const auto& p = sys.particles;
  long n = 0;
  for (size_t k = 0; k < pl.size(); ++k) {
    if (pl.bond[k] < 0 || sys.bonds[static_cast<size_t>(pl.bond[k])].state != 0) continue;
    const uint32_t a = pl.i[k], b = pl.j[k];
    const double dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a], rs = p.r[a] + p.r[b];
    n += dx * dx + dy * dy >= rs * rs;
  }
  return n;
}

struct TimedSteps {
  double wall = 0;                       // [s], the steps only
  double contacts = 0, interactions = 0;  // per step, sampled every 100 steps outside the timing
  double candidates = 0;                  // neighbour-list pairs per step (touching or within the skin)
};

TimedSteps time_steps(dem::DemSystem& sys, long steps) {
  TimedSteps t;
  // the samples after steps 1, 101, 201, ...: chunks of 1, then of 100
  for (long k = 0; k < steps;) {
    const long chunk = k == 0 ? 1 : std::min(100L, steps - k);
    const auto t0 = std::chrono::steady_clock::now();
    sys.advance(chunk);
    t.wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    k += chunk;
    if ((k - 1) % 100 == 0) {
      t.contacts += static_cast<double>(sys.stats.contacts);
      t.interactions += static_cast<double>(sys.stats.contacts + gapped_bonds(sys));
      t.candidates += static_cast<double>(sys.pairs().size());
    }
  }
  const double samples = static_cast<double>((steps + 99) / 100);
  t.contacts /= samples;
  t.interactions /= samples;
  t.candidates /= samples;
  return t;
}

void put_timing(io::Json& j, const TimedSteps& t, const BenchDemOptions& o) {
  j["wall_time_s"] = t.wall;
  j["particle_steps_per_s"] = static_cast<double>(o.particles) * static_cast<double>(o.steps) / t.wall;
  j["steps_per_s"] = static_cast<double>(o.steps) / t.wall;
  j["contacts_per_particle"] = 2.0 * t.contacts / static_cast<double>(o.particles);
  j["interactions_per_step"] = t.interactions;
  j["candidate_pairs_per_step"] = t.candidates;
  j["time_per_interaction_step_s"] = t.wall / (static_cast<double>(o.steps) * t.interactions);
}

// The bonded workload: the reference's hydrate (268 K, 10 MPa, rho_H/rho_w 0.8) at S_Hb,
// bonds at gaps < 5 % of the mean diameter, the same steps from the same state.
io::Json bonded_run(dem::DemSystem& bonded, const BenchDemOptions& o, const TimedSteps& unbonded) {
  dem::BondSettings b;
  b.saturation = o.bonded_saturation;
  b.props = models::hydrate_properties(10e6, 268.0, 0.8);
  const dem::BondReport rep = dem::activate_bonds(bonded, b);
  const TimedSteps t = time_steps(bonded, o.steps);
  long intact = 0;
  for (const auto& bd : bonded.bonds) intact += bd.state == 0;
  io::Json jb = io::Json::object();
  jb["saturation"] = rep.saturation;
  jb["bonds_initial"] = rep.bonds;
  jb["bonds_intact_at_end"] = intact;
  put_timing(jb, t, o);
  jb["time_over_unbonded"] = t.wall / unbonded.wall;
  // the "cost of a bonded pair against an unbonded one": whole-step time per
  // interaction (touching pair or intact bond), so per-grain work counts against both
  jb["time_per_interaction_over_unbonded"] = (t.wall / t.interactions) / (unbonded.wall / unbonded.interactions);
  return jb;
}

}  // namespace

io::Json bench_dem(const BenchDemOptions& o) {
  if (o.particles < 10 || o.steps < 1) throw ConfigError("bench dem: needs --particles >= 10 and --steps >= 1");
  if (o.workload != "settled" && o.workload != "deposition")
    throw ConfigError("bench dem: --workload must be \"settled\" or \"deposition\", got \"" + o.workload + "\"");
  const bool deposition = o.workload == "deposition";
  if (deposition && o.bonded_saturation > 0) throw ConfigError("bench dem: --bonded times the settled workload only");
  parallel::set_threads(o.threads);
  SettledState st = deposition ? deposition_state(o) : settled_state(o);
  dem::DemSystem& s = st.s;
  if (!o.lammps_dir.empty()) write_lammps(s, o.lammps_dir, o.workload, o.steps, deposition ? 0.0 : kBenchWallSpeed);
  dem::DemSystem bonded;
  if (o.bonded_saturation > 0) bonded = s;  // the same settled state, bonded in bonded_run
  const long rebuilds0 = s.stats.rebuilds;
  const dem::RebuildTimes rt0 = s.rebuild_times;
  const TimedSteps t = time_steps(s, o.steps);
  io::Json j = io::Json::object();
  j["benchmark"] = "dem";
  j["workload"] = o.workload;
  j["particles"] = o.particles;
  j["steps"] = o.steps;
  j["threads"] = o.threads;
  j["dem_vector_isa"] = simd::isa_name(simd::vector_isa());  // MHBS_DEM_SIMD chooses another
  j["timestep_s"] = s.dt;
  j["settle_steps"] = st.settle_steps;
  j["settle_wall_time_s"] = st.settle_wall_s;  // untimed in the throughput
  j["settled_kinetic_energy_per_grain_J"] = kSettledKePerGrain;
  j["settled_unbalanced_force_ratio"] = kSettledForceRatio;
  j["unbalanced_force_ratio_at_start"] = st.ufr0;
  j["column_height_at_start_m"] = st.height;
  put_timing(j, t, o);
  j["coordination_number_at_start"] = st.coordination0;
  j["kinetic_energy_at_start_J"] = st.ke0;
  j["kinetic_energy_translation_at_start_J"] = st.ke0_translation;  // what LAMMPS's thermo ke counts
  j["neighbour_rebuilds"] = s.stats.rebuilds - rebuilds0;
  // where the rebuilds' time goes, in the timed steps (dem::RebuildTimes)
  const dem::RebuildTimes& rt = s.rebuild_times;
  io::Json rj = io::Json::object();
  rj["binning_s"] = rt.binning - rt0.binning;
  rj["search_s"] = rt.search - rt0.search;
  rj["bonds_s"] = rt.bonds - rt0.bonds;
  rj["history_s"] = rt.history - rt0.history;
  rj["walls_s"] = rt.walls - rt0.walls;
  rj["tables_s"] = rt.tables - rt0.tables;
  const double rebuild_s = rt.total() - rt0.total();
  j["rebuild_wall_time_s"] = rebuild_s;
  j["rebuild_wall_time_split"] = rj;
  j["rebuild_share_of_wall_time"] = rebuild_s / t.wall;
  // grains that left the box during the timed steps (LAMMPS stops on such a grain)
  long outside = 0;
  for (size_t k = 0; k < s.particles.size(); ++k) outside += !s.inside_box(k);
  j["grains_outside_box_at_end"] = outside;
  j["dem_memory_bytes"] = static_cast<double>(s.memory_bytes());
  if (o.bonded_saturation > 0) j["bonded"] = bonded_run(bonded, o, t);
  j["peak_rss_bytes"] = static_cast<double>(peak_rss_bytes());
  return j;
}

io::Json bench_cu(const BenchCuOptions& o) {
  if (!(o.strain > 0 && o.strain <= 0.5))
    throw ConfigError(fmt::format("mhbs bench cu: --strain must be in (0, 0.5], got {}", o.strain));
  scenes::RunOptions r;
  r.output = o.output;
  r.force = true;
  r.overrides = {fmt::format("stages.shear.max_strain={}", o.strain),
                 fmt::format("stages.shear.residual_from={}", 0.8 * o.strain), "scene.vtk_strain_interval=0"};
  r.overrides.insert(r.overrides.end(), o.overrides.begin(), o.overrides.end());
  const std::string dir = scenes::run_config(o.config, r);
  const io::Json s = io::read_json(dir + "/summary.json");
  auto num = [&](const io::Json& j, const char* k) { return j.contains(k) && j[k].is_number() ? j[k].get<double>() : NAN; };
  io::Json j = io::Json::object();
  j["benchmark"] = "cu";
  j["dem_vector_isa"] = simd::isa_name(simd::vector_isa());
  j["config"] = o.config;
  j["run"] = dir;
  j["max_strain"] = o.strain;
  j["particles"] = s["particles"];
  j["bonds_initial"] = s["bonds_initial"];
  j["strain_rate_1_s"] = s["strain_rate_1_s"];
  j["wall_time_s"] = s["wall_time_s"];
  j["wall_time_split"] = s["wall_time_split"];
  const double wall = num(s, "wall_time_s");
  const io::Json& sp = s["wall_time_split"];
  j["fluid_and_coupling_share"] = (num(sp, "fluid_s") + num(sp, "coupling_s")) / wall;
  // The shear's steps (dem_steps counts the system's from the sample's preparation on); the
  // dem_s timer covers the shear's coupled DEM substeps.
  const double shear_steps = num(s, "shear_dem_steps");
  j["dem_steps"] = shear_steps;
  j["dem_timestep_s"] = s["timestep_s"];
  j["dem_particle_steps_per_s"] = num(s, "particles") * shear_steps / num(sp, "dem_s");
  j["dem_substeps"] = s["dem_substeps"];
  const double intervals = shear_steps / num(s, "dem_substeps");
  j["coupling_intervals"] = intervals;
  const io::Json& fs = s["fluid_solver"];
  j["fluid_model"] = fs["model"];
  j["fluid_integrator"] = fs["integrator"];  // the cvode_* keys count its steps, whichever it is
  j["cvode_steps"] = fs["steps"];
  j["cvode_steps_per_interval"] = num(fs, "steps") / intervals;
  j["cvode_error_test_failures"] = fs["error_test_failures"];
  j["cvode_linear_setups"] = fs["linear_setups"];
  j["cvode_rhs_evals"] = fs["rhs_evals"];
  j["fluid_fallback_intervals"] = fs["fallback_intervals"];
  j["peak_q_Pa"] = s["peak_q_Pa"];
  j["axial_strain_at_peak"] = s["axial_strain_at_peak"];
  j["max_excess_pore_pressure_Pa"] = s["max_excess_pore_pressure_Pa"];
  j["bonds_broken"] = num(s, "bonds_broken_tension") + num(s, "bonds_broken_compression") + num(s, "bonds_broken_shear");
  j["peak_rss_bytes"] = static_cast<double>(peak_rss_bytes());
  return j;
}

}  // namespace mhbs::tools
