// Shared by the calibration's sources (src/campaign/calibrate*.cpp): the target names a
// calibration file may use, the optimisers by name, and the campaign's case naming.
#pragma once
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlopt.hpp>

#include "mhbs/campaign/campaign.hpp"

namespace mhbs::campaign::calib {

inline const std::vector<std::string> kCaseQuantities{"peak_q_Pa",       "axial_strain_at_peak", "p_eff_at_peak_Pa",
                                               "max_excess_pore_pressure_Pa", "residual_q_Pa",
                                               "skempton_A_at_peak", "void_ratio_consolidated"};
inline const std::vector<std::string> kEnvelopeFits{"effective.phi_deg", "effective.c_Pa", "total.phi_deg", "total.c_Pa"};
inline const std::vector<std::string> kSrFits{"santamarina_ruppel.a", "santamarina_ruppel.b", "santamarina_ruppel.c",
                                       "santamarina_ruppel.b_q_maxc_Pa"};
inline const std::map<std::string, nlopt::algorithm> kOptimisers{
    {"bobyqa", nlopt::LN_BOBYQA}, {"cobyla", nlopt::LN_COBYLA}, {"neldermead", nlopt::LN_NELDERMEAD},
    {"sbplx", nlopt::LN_SBPLX}};

inline std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

inline std::string g17(double v) { return fmt::format("{:.17g}", v); }

// a condition's confining pressures [Pa] and one case's name, as the campaign makes them
inline const std::vector<double>& condition_pressures(const CampaignSpec& sp, const Condition& k) {
  return k.confining_pressures_Pa.empty() ? sp.confining_pressures_Pa : k.confining_pressures_Pa;
}
inline std::string case_name(const std::string& condition, double p) { return fmt::format("{}_{:.10g}MPa", condition, p * 1e-6); }


}  // namespace mhbs::campaign::calib
