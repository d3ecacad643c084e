// Exact (bitwise) save and restore of a DemSystem for checkpoints.
#pragma once
#include <string>

#include "mhbs/dem/system.hpp"

namespace mhbs::dem {

std::string save_dem(DemSystem& s);
void load_dem(const std::string& blob, DemSystem& s, const std::string& what);
/// The number of particles in a save_dem() blob, without restoring it.
size_t saved_particle_count(const std::string& blob, const std::string& what);

}  // namespace mhbs::dem
