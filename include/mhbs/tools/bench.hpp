// `mhbs bench dem`: DEM throughput on a fixed workload: N disks (6000 by default) of the
// manuscript's PSD (d50 = 7.6 mm, Cu = 1.3) in a box 400 mm wide at 6000 disks and widened as
// N (a column 0.82-0.84 m tall at every size once settled), settled under gravity until at rest
// and balanced (not timed, reported apart), then `steps` steps with the top wall moving down
// (timed); or the deposition of a loose lattice (workload "deposition").
#pragma once
#include <string>
#include <vector>

#include "mhbs/io/json.hpp"

namespace mhbs::tools {

struct BenchDemOptions {
  long particles = 6000;
  long steps = 20000;
  int threads = 1;
  unsigned long seed = 1;
  std::string lammps_dir;  ///< if set: write the settled state and a LAMMPS input here
  double bonded_saturation = 0;  ///< > 0: also time the settled state with hydrate bonds at this S_Hb
  /// "settled" (the lid moving down on a settled column) | "deposition" (a loose lattice falling
  /// under gravity: lists rebuilt every few steps)
  std::string workload = "settled";
};

io::Json bench_dem(const BenchDemOptions& o);

/// `mhbs bench cu`: a CU config (the reference by default) run to a fixed axial strain, so
/// speed is measured the same way every time: wall time and its split, DEM and CVODE steps,
/// CVODE steps per coupling interval, and the headline values.
struct BenchCuOptions {
  std::string config = "configs/cu_reference.toml";
  double strain = 0.03;                ///< max_strain of the timed run
  std::string output = "runs/bench_cu";
  std::vector<std::string> overrides;  ///< --set key=value, after the bench's own
};

io::Json bench_cu(const BenchCuOptions& o);

}  // namespace mhbs::tools
