// Pieces of summary.json shared by the scenes: solver statistics, versions, the grain sizes.
#pragma once
#include <string>

#include "mhbs/dem/particles.hpp"
#include "mhbs/fluid/integrator.hpp"
#include "mhbs/io/json.hpp"

namespace mhbs::io {

Json integrator_stats_json(const fluid::IntegratorStats& s, const std::string& name, const std::string& model);
Json versions_json();
/// d50, d10, d60, Cu, d_min, d_max [m] of the particles (by mass, 2D).
Json psd_report(const dem::Particles& p);

}  // namespace mhbs::io
