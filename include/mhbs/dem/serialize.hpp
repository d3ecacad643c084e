// Exact (bitwise) save and restore of a DemSystem for checkpoints.
#pragma once
#include <string>

#include "mhbs/dem/system.hpp"

namespace mhbs::dem {

std::string save_dem(DemSystem& s);
void load_dem(const std::string& blob, DemSystem& s, const std::string& what);

}  // namespace mhbs::dem
