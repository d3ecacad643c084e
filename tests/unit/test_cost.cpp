// The a-priori cost of a CU test (campaign::estimate_run): it follows the DEM step the test will
// take, from the settings its scene describes.
#include <cmath>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "mhbs/campaign/campaign.hpp"
#include "mhbs/scenes/scene.hpp"

using namespace mhbs;

namespace {

// the reference CU test with `set`, its disks counted from the preparation's config (wherever the
// test runs: the config's sample paths are relative to the source tree), at the bond stiffness rule
// the cost constants were measured with (2Et; the shipped default is EBt/h) unless `set` says otherwise
io::Json described(std::vector<std::string> set, bool as_shipped = false) {
  set.insert(set.begin(), {"sample.prepare=\"" + std::string(MHBS_CONFIG_DIR) + "/sample_prep.toml\"",
                           "sample.checkpoint=\"no/such/sample.ckpt\""});
  if (!as_shipped) set.insert(set.begin(), "dem.bonds.bond_stiffness_rule=\"2Et\"");
  return scenes::load_scene(std::string(MHBS_CONFIG_DIR) + "/cu_reference.toml", set).scene->describe();
}

double ratio(const std::vector<std::string>& set) { return campaign::dem_step_ratio(described(set)); }

}  // namespace

TEST_CASE("cost: the CU estimate follows the DEM step: timestep factor, contact, wall and bond stiffness") {
  // the reference settings are the cost constants' own
  CHECK(ratio({}) == doctest::Approx(1.0).epsilon(1e-3));
  CHECK(ratio({"conditions.hydrate_saturation=0"}) == doctest::Approx(1.0).epsilon(1e-12));
  // dt ~ factor: a quarter of the factor, four times the steps
  CHECK(ratio({"dem.timestep_factor=0.05"}) == doctest::Approx(4.0).epsilon(1e-3));
  // a clean test ten times stiffer in both springs: sqrt(10) (3.2x measured, design.md)
  const std::vector<std::string> stiff = {"conditions.hydrate_saturation=0", "dem.contact.normal_stiffness=\"6e8 N/m\"",
                                          "dem.contact.shear_stiffness=\"4e8 N/m\"", "dem.wall.normal_stiffness=\"6e8 N/m\""};
  CHECK(ratio(stiff) == doctest::Approx(std::sqrt(10.0)).epsilon(1e-9));
  // bonds in parallel take part of the stiffening: 1.41x for the bonded test (1.4x measured)
  const double bonded_stiff = ratio({"dem.contact.normal_stiffness=\"6e8 N/m\"", "dem.contact.shear_stiffness=\"4e8 N/m\"",
                                     "dem.wall.normal_stiffness=\"6e8 N/m\""});
  CHECK(bonded_stiff > 1.35);
  CHECK(bonded_stiff < 1.45);
  // rule EBt/h: the 2.3x shorter step measured at the reference settings
  CHECK(ratio({"dem.bonds.bond_stiffness_rule=\"EBt/h\""}) == doctest::Approx(2.3).epsilon(0.01));
  // which is the shipped default's (docs/model-choices.md)
  CHECK(campaign::dem_step_ratio(described({}, true)) == doctest::Approx(2.3).epsilon(0.01));
  // a wall far stiffer than the grains sets the step: half its 1e12 N/m against the reference's
  // stiffest pair, 3 (k_s + 2/3 x 2Et) with E = 244.9 MPa (`mhbs props --temperature "268 K"`)
  const double k_ref = 3.0 * (4e7 + 2.0 / 3.0 * 2.0 * 244.88e6);
  CHECK(ratio({"dem.wall.normal_stiffness=\"1e12 N/m\""}) == doctest::Approx(std::sqrt(0.5e12 / k_ref)).epsilon(1e-4));
  const io::Json ref = described({}), slow = described({"dem.timestep_factor=0.05"});
  REQUIRE(std::isfinite(campaign::estimate_run(ref).run_s));
  CHECK(campaign::estimate_run(ref).run_s > 0);
  // and the wall time with its DEM share (0.8 of a bonded test's): 0.2 + 0.8 x 4
  CHECK(campaign::dem_cost_factor(slow) == doctest::Approx(3.4).epsilon(1e-3));
  CHECK(campaign::estimate_run(slow).run_s == doctest::Approx(3.4 * campaign::estimate_run(ref).run_s).epsilon(1e-3));
}
