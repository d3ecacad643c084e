// Bond activation ([M] §5.2, model.md §3.1): after the 1D consolidation every contact or
// near-contact with a gap below `gap_fraction` x the mean diameter is bonded; the widths
// B_i = lambda 2 Rbar_i are sized by bisection on lambda so that the bond area reaches the
// target S_Hb of the void area.
#pragma once
#include <string>

#include "mhbs/dem/system.hpp"
#include "mhbs/models/hydrate.hpp"

namespace mhbs::dem {

struct BondSettings {
  double saturation = 0.25;       ///< target S_Hb (fraction of the void area)
  double gap_fraction = 0.05;     ///< activation gap / mean diameter
  models::EnvelopeReading reading = models::EnvelopeReading::A;
  models::BondStiffnessRule stiffness = models::BondStiffnessRule::TwoEt;
  double rolling_length_factor = 1.0;
  models::HydrateProps props;             ///< q_t, q_c, E at the test conditions
};

struct BondReport {
  long bonds = 0;
  double saturation = 0;          ///< achieved S_Hb
  double lambda = 0;
  double B_mean = 0, B_min = 0, B_max = 0;
  double h_mean = 0, h_max = 0;
  double void_area = 0;
};

/// Bond the system's contacts and near-contacts (needs the box for the void area).
BondReport activate_bonds(DemSystem& s, const BondSettings& b);

}  // namespace mhbs::dem
