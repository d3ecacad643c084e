// Shared pieces of the granular scenes: [dem] settings, the [sample] description, the
// manuscript's sample preparation (multilayer under-compaction + 1D consolidation,
// [M] §5.1-5.2), quasi-static relaxation, a restartable time-series recorder and the
// DEM part of the VTK output.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mhbs/core/config.hpp"
#include "mhbs/core/log.hpp"
#include "mhbs/dem/psd.hpp"
#include "mhbs/dem/system.hpp"
#include "mhbs/core/checkpoint.hpp"
#include "mhbs/io/json.hpp"
#include "mhbs/io/output.hpp"
#include "mhbs/scenes/common.hpp"
#include "mhbs/sim/recorder.hpp"

namespace mhbs::scenes {

/// [dem], [dem.contact], [dem.wall]
struct DemConfig {
  models::ContactParams contact;
  models::ContactModel model = models::ContactModel::JiangRolling;
  dem::Wall wall;            ///< prototype: stiffness, friction, damping of the box walls
  TimestepConfig timestep;
  int threads = 1;
  double local_damping = 0;  ///< for the stage that uses this config
};
DemConfig read_dem(const Section& dem);
/// Apply contact and wall settings to a system (existing contacts keep their history).
void apply_dem(const DemConfig& c, dem::DemSystem& s);

/// [sample] and [sample.psd] and the preparation stages of [M] §5.1-5.2.
struct SamplePrepConfig {
  long particles = 6000;
  double width = 0.4;
  double density = 2600;
  uint64_t seed = 1;
  dem::Psd psd;
  std::vector<double> layer_void_ratios{0.27, 0.269, 0.265, 0.259, 0.25};
  double generation_solid_fraction = 0.45;
  double generation_friction = 1.0;
  double wall_speed = 0.5;
  double local_damping = 0.7;
  double target_void_ratio = 0.22;
  double void_ratio_tolerance = 0.005;
  double final_friction = 0.1;          ///< friction while compacting to the target e_p
  double consolidation_stress = 2e5;    ///< 1D consolidation [Pa]
  double consolidation_friction = 0.5;
  double relax_force_ratio = 1e-3;      ///< unbalanced force ratio that ends a relaxation
  long relax_max_steps = 60000;
};
SamplePrepConfig read_sample_prep(const Section& sample, const Section& stages);

/// Run the preparation on an empty system (box walls are added). `progress` is called with
/// a label and a fraction. Returns a JSON report (void ratios, sizes, times).
io::Json prepare_sample(dem::DemSystem& s, const SamplePrepConfig& c, const DemConfig& d,
                        const std::function<void(const std::string&, double)>& progress);

/// Step until the unbalanced force ratio is below `ratio` (checked every 100 steps) and the
/// servo walls are within `stress_tol` of their targets, or `max_steps`. Returns the steps.
long relax(dem::DemSystem& s, double ratio, long max_steps, double stress_tol = 0.01,
           const std::function<void()>& each = {});

using sim::SeriesRecorder;

/// Particles (radius, velocity, rotation, contact count) and force chains (contact lines
/// with the normal force) as VTK PolyData.
std::string vtp_dem(const dem::DemSystem& s);

/// Summary of the particle-size distribution actually generated.
io::Json psd_report(const dem::Particles& p);

}  // namespace mhbs::scenes
