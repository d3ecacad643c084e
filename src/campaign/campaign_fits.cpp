// `mhbs fit`: the strength fits over a campaign folder's finished cases (model.md §0, §6;
// [M] §6, eq. 30): Mohr-Coulomb envelopes per condition and the Santamarina-Ruppel relation
// over the saturation series, to fits.json and fits.csv.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>

#include "mhbs/analysis/strength_fits.hpp"
#include "mhbs/campaign/campaign.hpp"
#include "mhbs/core/error.hpp"

namespace fs = std::filesystem;

namespace mhbs::campaign {
namespace {

constexpr double kDeg = 180.0 / M_PI;

/// One finished case's peak state and its test conditions.
struct Peak {
  std::string name, condition;
  std::vector<std::string> series;
  int sample = 1;  ///< 1-based index in the campaign's ensemble
  double T = 0, P = 0, S = 0, s3 = 0;
  double q = 0, p_eff = 0, p_tot = 0, e = 0, u_max = 0, q_res = 0, eps_peak = 0, eps_umax = NAN, A = NAN;
  double margin = NAN;  ///< back pressure - hydrate equilibrium pressure [Pa]
};

using analysis::mean_se;
using analysis::MeanSe;

/// The peaks grouped by sample, samples in increasing order.
std::map<int, std::vector<const Peak*>> by_sample(const std::vector<const Peak*>& v) {
  std::map<int, std::vector<const Peak*>> m;
  for (const auto* p : v) m[p->sample].push_back(p);
  return m;
}

/// by_sample for the samples that have every case the fullest one has: a campaign stopped
/// part-way leaves some short, and their fit over fewer points would be averaged into the
/// rest. The samples left out go into `left` (their numbers).
std::map<int, std::vector<const Peak*>> complete_samples(const std::vector<const Peak*>& v, io::Json& left) {
  std::map<int, std::vector<const Peak*>> m = by_sample(v);
  size_t most = 0;
  for (const auto& [k, ps] : m) most = std::max(most, ps.size());
  left = io::Json::array();
  for (auto it = m.begin(); it != m.end();) {
    if (it->second.size() < most) {
      left.push_back(it->first);
      it = m.erase(it);
    } else {
      ++it;
    }
  }
  return m;
}

/// fits.csv in long format: fit, condition, parameter, value, std_error, unit, r2, points.
class FitsCsv {
 public:
  explicit FitsCsv(const fs::path& path) : out_(path) { out_ << "fit,condition,parameter,value,std_error,unit,r2,points\n"; }
  void row(const std::string& fit, const std::string& cond, const std::string& par, double v, double se,
           const std::string& unit, double r2, size_t n) {
    out_ << fmt::format("{},{},{},{:.10g},{:.6g},{},{:.6g},{}\n", fit, cond, par, v, se, unit, r2, n);
  }

 private:
  std::ofstream out_;
};

// campaign.json of a campaign folder (an empty object if there is none)
io::Json read_campaign_record(const fs::path& d) {
  return fs::exists(d / "campaign.json") ? io::read_json((d / "campaign.json").string()) : io::Json::object();
}

FitSettings read_fit_settings(const io::Json& c) {
  FitSettings f;
  if (const io::Json* j = io::find(c, "fit_settings")) {
    f.qc_T_K = io::number_or(*j, "q_maxc_T_K", f.qc_T_K);
    f.qc_back_pressure_Pa = io::number_or(*j, "q_maxc_back_pressure_Pa", f.qc_back_pressure_Pa);
    f.hydrate_density = io::number_or(*j, "hydrate_density_ratio", f.hydrate_density);
    f.T_ratio_kelvin = io::bool_or(*j, "T_ratio_kelvin", f.T_ratio_kelvin);
    f.sr_series = io::string_or(*j, "sr_series", f.sr_series);
    f.sr_normaliser = io::string_or(*j, "sr_normaliser", f.sr_normaliser);
  }
  return f;
}

Peak peak_of(const io::Json& c, const io::Json& s, const std::string& sfile) {
  Peak p;
  p.name = io::string_or(c, "name", "");
  const io::Json* meta = io::find(c, "meta");
  p.condition = meta ? io::string_or(*meta, "condition", p.name) : p.name;
  if (meta) p.sample = static_cast<int>(io::number_or(*meta, "sample", 1));
  if (meta)
    if (const io::Json* se = io::find(*meta, "series"); se && se->is_array())
      for (const auto& x : *se) p.series.push_back(x.get<std::string>());
  const io::Json* cond = io::find(s, "conditions");
  if (!cond) throw Error(sfile + " has no conditions (not a CU run?)");
  p.T = io::number_or(*cond, "T_K", NAN);
  p.P = io::number_or(*cond, "back_pressure_Pa", NAN);
  p.S = io::number_or(*cond, "S_Hb", NAN);
  p.s3 = io::number_or(*cond, "confining_pressure_eff_Pa", NAN);
  // runs with dem.bonds.formed = "after_consolidation" before the summary fix lack sigma_3'
  // in their conditions: the campaign's own record of the case has it
  if (std::isnan(p.s3) && meta) p.s3 = io::number_or(*meta, "confining_pressure_eff_Pa", NAN);
  p.q = io::number_or(s, "peak_q_Pa", NAN);
  p.p_eff = io::number_or(s, "p_eff_at_peak_Pa", NAN);
  p.p_tot = io::number_or(s, "p_at_peak_Pa", NAN) - p.P;  // total stress relative to the back pressure
  p.e = io::number_or(s, "void_ratio_consolidated", NAN);
  p.u_max = io::number_or(s, "max_excess_pore_pressure_Pa", NAN);
  p.eps_umax = io::number_or(s, "axial_strain_at_max_excess_pore_pressure", NAN);
  p.q_res = io::number_or(s, "residual_q_Pa", NAN);
  p.eps_peak = io::number_or(s, "axial_strain_at_peak", NAN);
  p.A = io::number_or(s, "skempton_A_at_peak", NAN);
  p.margin = io::number_or(s, "hydrate_stability_margin_Pa", NAN);
  return p;
}

// The finished cases of the manifest; `skipped` counts the others.
std::vector<Peak> read_peaks(const fs::path& d, int& skipped) {
  const io::Json man = io::read_json((d / "manifest.json").string());
  const io::Json* cases = io::find(man, "cases");
  if (!cases || !cases->is_array()) throw Error((d / "manifest.json").string() + " has no cases");
  std::vector<Peak> peaks;
  skipped = 0;
  for (const auto& c : *cases) {
    const fs::path sfile = fs::path(io::string_or(c, "dir", "")) / "summary.json";
    if (!fs::exists(sfile)) { ++skipped; continue; }
    const io::Json s = io::read_json(sfile.string());
    if (io::string_or(s, "status", "") != "completed") { ++skipped; continue; }
    peaks.push_back(peak_of(c, s, sfile.string()));
  }
  return peaks;
}

io::Json peaks_json(const std::vector<Peak>& peaks) {
  io::Json table = io::Json::array();
  for (const auto& p : peaks) {
    io::Json j = io::Json::object();
    j["case"] = p.name;
    j["condition"] = p.condition;
    j["sample"] = p.sample;
    j["T_K"] = p.T;
    j["back_pressure_Pa"] = p.P;
    j["S_Hb"] = p.S;
    j["confining_pressure_eff_Pa"] = p.s3;
    j["peak_q_Pa"] = p.q;
    j["axial_strain_at_peak"] = p.eps_peak;
    j["p_eff_at_peak_Pa"] = p.p_eff;
    j["p_total_at_peak_minus_back_pressure_Pa"] = p.p_tot;
    j["max_excess_pore_pressure_Pa"] = p.u_max;
    j["axial_strain_at_max_excess_pore_pressure"] = p.eps_umax;
    j["residual_q_Pa"] = p.q_res;
    j["void_ratio_consolidated"] = p.e;
    j["skempton_A_at_peak"] = p.A;
    j["hydrate_stability_margin_Pa"] = p.margin;
    table.push_back(j);
  }
  return table;
}

// The headline values a case table carries, with their units: (key, member).
const std::vector<std::pair<const char*, double Peak::*>>& headline_fields() {
  static const std::vector<std::pair<const char*, double Peak::*>> f{
      {"peak_q_Pa", &Peak::q}, {"axial_strain_at_peak", &Peak::eps_peak}, {"p_eff_at_peak_Pa", &Peak::p_eff},
      {"max_excess_pore_pressure_Pa", &Peak::u_max},
      {"axial_strain_at_max_excess_pore_pressure", &Peak::eps_umax}, {"residual_q_Pa", &Peak::q_res},
      {"void_ratio_consolidated", &Peak::e}, {"skempton_A_at_peak", &Peak::A},
      {"hydrate_stability_margin_Pa", &Peak::margin}};
  return f;
}

// Per case (condition, sigma_3'): each headline as mean +- standard error over the samples;
// also to case_means.csv, and every sample's row to cases.csv.
io::Json case_means_json(const std::vector<Peak>& peaks, const fs::path& dir) {
  std::vector<std::pair<std::string, double>> order;
  std::map<std::pair<std::string, double>, std::vector<const Peak*>> by;
  for (const auto& p : peaks) {
    const auto key = std::pair{p.condition, p.s3};
    if (!by.count(key)) order.push_back(key);
    by[key].push_back(&p);
  }
  // The strain of max u is a column where a run reports it (undrained runs since it was added to
  // the table): a folder published before, refitted, gives its published tables back unchanged.
  std::vector<std::pair<const char*, double Peak::*>> cols;
  for (const auto& f : headline_fields())
    if (f.second != &Peak::eps_umax ||
        std::any_of(peaks.begin(), peaks.end(), [](const Peak& p) { return std::isfinite(p.eps_umax); }))
      cols.push_back(f);
  std::ofstream all(dir / "cases.csv"), means(dir / "case_means.csv");
  all << "case,condition,sample,T_K,back_pressure_Pa,S_Hb,confining_pressure_eff_Pa";
  means << "condition,T_K,back_pressure_Pa,S_Hb,confining_pressure_eff_Pa,samples";
  for (const auto& [k, m] : cols) {
    all << "," << k;
    means << "," << k << "," << k << "_se";
  }
  all << "\n";
  means << "\n";
  for (const auto& p : peaks) {
    all << fmt::format("{},{},{},{:.10g},{:.10g},{:.10g},{:.10g}", p.name, p.condition, p.sample, p.T, p.P, p.S, p.s3);
    for (const auto& [k, m] : cols) all << fmt::format(",{:.10g}", p.*m);
    all << "\n";
  }
  io::Json table = io::Json::array();
  for (const auto& key : order) {
    const auto& v = by[key];
    io::Json j = io::Json::object();
    j["condition"] = key.first;
    j["T_K"] = v[0]->T;
    j["back_pressure_Pa"] = v[0]->P;
    j["S_Hb"] = v[0]->S;
    j["confining_pressure_eff_Pa"] = key.second;
    j["samples"] = static_cast<long>(v.size());
    means << fmt::format("{},{:.10g},{:.10g},{:.10g},{:.10g},{}", key.first, v[0]->T, v[0]->P, v[0]->S, key.second, v.size());
    for (const auto& [k, m] : cols) {
      std::vector<double> x;
      for (const auto* p : v) x.push_back(p->*m);
      const MeanSe ms = mean_se(x);  // over the samples that have the value
      j[k] = ms.mean;
      j[std::string(k) + "_se"] = ms.se;
      means << fmt::format(",{:.10g},{:.6g}", ms.mean, ms.se);
    }
    means << "\n";
    table.push_back(j);
  }
  return table;
}

io::Json envelope_json(const analysis::MohrCoulomb& m) {
  io::Json j = io::Json::object();
  j["phi_deg"] = m.phi * kDeg;
  j["se_phi_deg"] = m.se_phi * kDeg;
  j["c_Pa"] = m.c;
  j["se_c_Pa"] = m.se_c;
  j["r2"] = m.r2;
  j["points"] = static_cast<long>(m.n);
  return j;
}

// Mohr-Coulomb per condition: q_f = p_f sin(phi) + c cos(phi), effective and total (model.md §0).
// With an ensemble each sample's peaks get their own envelope and phi, c are the mean +- standard
// error over the samples (the sample scatter, not the regression's); one sample keeps the
// regression's standard errors.
io::Json envelope_over_samples(const std::vector<const Peak*>& v, bool effective) {
  std::vector<analysis::MohrCoulomb> fits;
  io::Json per = io::Json::array();
  io::Json left;
  for (const auto& [k, ps] : complete_samples(v, left)) {
    if (ps.size() < 2) continue;
    std::vector<double> p, q;
    for (const auto* x : ps) { p.push_back(effective ? x->p_eff : x->p_tot); q.push_back(x->q); }
    fits.push_back(analysis::fit_mohr_coulomb(p, q));
    io::Json j = envelope_json(fits.back());
    j["sample"] = k;
    per.push_back(j);
  }
  if (fits.empty()) throw Error("no sample has peaks at 2 confining pressures");
  if (fits.size() == 1) {
    io::Json j = envelope_json(fits[0]);
    j["samples"] = 1;
    j["uncertainty"] = "regression standard error (one sample)";
    if (!left.empty()) j["left_out_samples"] = left;
    return j;
  }
  std::vector<double> phi, c, r2;
  long n = 0;
  for (const auto& m : fits) { phi.push_back(m.phi * kDeg); c.push_back(m.c); r2.push_back(m.r2); n += static_cast<long>(m.n); }
  const MeanSe mp = mean_se(phi), mc = mean_se(c), mr = mean_se(r2);
  io::Json j = io::Json::object();
  j["phi_deg"] = mp.mean;
  j["se_phi_deg"] = mp.se;
  j["c_Pa"] = mc.mean;
  j["se_c_Pa"] = mc.se;
  j["r2"] = mr.mean;
  j["points"] = n;
  j["samples"] = static_cast<long>(fits.size());
  j["uncertainty"] = "standard error over the samples' envelopes";
  if (!left.empty()) j["left_out_samples"] = left;
  j["per_sample"] = per;
  return j;
}

io::Json envelopes_json(const std::vector<Peak>& peaks, FitsCsv& csv) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<const Peak*>> by;
  for (const auto& p : peaks) {
    if (!by.count(p.condition)) order.push_back(p.condition);
    by[p.condition].push_back(&p);
  }
  io::Json envs = io::Json::array();
  for (const auto& name : order) {
    const auto& v = by[name];
    io::Json e = io::Json::object();
    e["condition"] = name;
    e["T_K"] = v[0]->T;
    e["back_pressure_Pa"] = v[0]->P;
    e["S_Hb"] = v[0]->S;
    e["series"] = v[0]->series;
    e["points"] = static_cast<long>(v.size());
    size_t most = 0;
    for (const auto& [k, ps] : by_sample(v)) most = std::max(most, ps.size());
    if (most < 2) {
      e["error"] = "one confining pressure only; an envelope needs at least 2";
      envs.push_back(e);
      continue;
    }
    for (int k = 0; k < 2; ++k) {
      const char* which = k == 0 ? "effective" : "total";
      try {
        const io::Json m = envelope_over_samples(v, k == 0);
        e[which] = m;
        const std::string fit = std::string("mohr_coulomb_") + which;
        const auto n = static_cast<size_t>(io::number_or(m, "points", 0));
        csv.row(fit, name, "phi", io::number_or(m, "phi_deg", NAN), io::number_or(m, "se_phi_deg", NAN), "deg",
                io::number_or(m, "r2", NAN), n);
        csv.row(fit, name, "c", io::number_or(m, "c_Pa", NAN), io::number_or(m, "se_c_Pa", NAN), "Pa", io::number_or(m, "r2", NAN), n);
      } catch (const Error& err) {
        e[which]["error"] = err.what();
      }
    }
    envs.push_back(e);
  }
  return envs;
}

// Santamarina-Ruppel ([M] eq. 30) over the saturation series.
io::Json santamarina_ruppel_json(const std::vector<Peak>& peaks, const FitSettings& f, FitsCsv& csv) {
  const double q_maxc = analysis::reference_q_maxc(f.qc_T_K, f.qc_back_pressure_Pa, f.hydrate_density, f.T_ratio_kelvin);
  io::Json sr = io::Json::object();
  sr["form"] = "sigma_peak = a sigma3' + b q_maxc (S_Hb/n)^c, sigma_peak = peak 2D q";
  sr["series"] = f.sr_series;
  sr["normaliser_n"] = f.sr_normaliser;
  sr["q_maxc_Pa"] = q_maxc;
  sr["q_maxc_source"] = fmt::format("hydrate property model (model.md §2) at T = {:g} K, p_c = {:g} MPa, rho/rho_w = {:g}, {}",
                                    f.qc_T_K, f.qc_back_pressure_Pa * 1e-6, f.hydrate_density,
                                    f.T_ratio_kelvin ? "T/T0 in kelvin" : "T/T0 in degC");
  sr["manuscript"] = io::Json::object();
  sr["manuscript"]["a"] = 0.18;
  sr["manuscript"]["b"] = 0.08;
  sr["manuscript"]["c"] = 1.15;
  sr["manuscript"]["q_maxc_Pa"] = 11.45e6;
  // only the product b q_max,c is identified by the data: compare it, not b
  sr["manuscript"]["b_q_maxc_Pa"] = 0.08 * 11.45e6;
  sr["manuscript"]["q_maxc_source"] = "[M] §6.3: 11.45 MPa 'at 283 K and 10 MPa', reproduced only with T/T0 in kelvin "
                                      "(model.md §2)";
  // the series' peaks, by sample; each sample fitted alone, the parameters then averaged over
  // the samples (mean +- standard error) when there are several
  std::vector<const Peak*> in_series;
  for (const auto& p : peaks) {
    bool in = false;
    for (const auto& t : p.series) in |= t == f.sr_series;
    if (in) in_series.push_back(&p);
  }
  sr["points"] = static_cast<long>(in_series.size());
  std::vector<analysis::SantamarinaRuppel> fits;
  io::Json per = io::Json::array();
  std::string last_error = "no points in the series";
  io::Json left;
  for (const auto& [k, ps] : complete_samples(in_series, left)) {
    std::vector<double> s3, s, y;
    for (const auto* p : ps) {
      const double n = f.sr_normaliser == "porosity" ? p->e / (1.0 + p->e) : p->e;
      s3.push_back(p->s3);
      s.push_back(p->S / n);
      y.push_back(p->q);
    }
    try {
      fits.push_back(analysis::fit_santamarina_ruppel(s3, s, y, q_maxc));
      const auto& r = fits.back();
      io::Json j = io::Json::object();
      j["sample"] = k;
      for (auto [key, v] : {std::pair{"a", r.a}, {"b", r.b}, {"c", r.c}, {"r2", r.r2}}) j[key] = v;
      j["b_q_maxc_Pa"] = r.b * q_maxc;
      j["converged"] = r.converged;
      per.push_back(j);
    } catch (const Error& e) {
      last_error = e.what();
    }
  }
  if (!left.empty()) sr["left_out_samples"] = left;
  if (fits.empty()) {
    sr["error"] = last_error;
    return sr;
  }
  double a, se_a, b, se_b, c, se_c, r2;
  bool converged = true;
  int iterations = 0;
  size_t n = 0;
  if (fits.size() == 1) {
    const auto& r = fits[0];
    a = r.a, se_a = r.se_a, b = r.b, se_b = r.se_b, c = r.c, se_c = r.se_c, r2 = r.r2;
    converged = r.converged, iterations = r.iterations, n = r.n;
    sr["samples"] = 1;
    sr["uncertainty"] = "regression standard errors (one sample)";
  } else {
    std::vector<double> va, vb, vc, vr;
    for (const auto& r : fits) {
      va.push_back(r.a), vb.push_back(r.b), vc.push_back(r.c), vr.push_back(r.r2);
      converged &= r.converged, iterations = std::max(iterations, r.iterations), n += r.n;
    }
    const MeanSe ma = mean_se(va), mb = mean_se(vb), mc = mean_se(vc);
    a = ma.mean, se_a = ma.se, b = mb.mean, se_b = mb.se, c = mc.mean, se_c = mc.se, r2 = mean_se(vr).mean;
    sr["samples"] = static_cast<long>(fits.size());
    sr["uncertainty"] = "standard error over the samples' fits";
    sr["per_sample"] = per;
  }
  for (auto [k, v] : {std::pair{"a", a}, {"se_a", se_a}, {"b", b}, {"se_b", se_b}, {"c", c}, {"se_c", se_c}, {"r2", r2}}) sr[k] = v;
  sr["b_q_maxc_Pa"] = b * q_maxc;
  sr["se_b_q_maxc_Pa"] = se_b * q_maxc;
  sr["converged"] = converged;
  sr["iterations"] = iterations;
  csv.row("santamarina_ruppel", f.sr_series, "a", a, se_a, "1", r2, n);
  csv.row("santamarina_ruppel", f.sr_series, "b", b, se_b, "1", r2, n);
  csv.row("santamarina_ruppel", f.sr_series, "c", c, se_c, "1", r2, n);
  csv.row("santamarina_ruppel", f.sr_series, "q_maxc", q_maxc, 0.0, "Pa", r2, n);
  csv.row("santamarina_ruppel", f.sr_series, "b_q_maxc", b * q_maxc, se_b * q_maxc, "Pa", r2, n);
  return sr;
}

// A published folder (docs/table1: fits.json with its peaks, no manifest): the peaks as the
// fits that wrote it read them, each condition's series from its envelope.
std::vector<Peak> published_peaks(const io::Json& fj, const std::string& file) {
  const io::Json* table = io::find(fj, "peaks");
  if (!table || !table->is_array() || table->empty()) throw Error(file + " has no peaks to refit");
  std::map<std::string, std::vector<std::string>> series;
  if (const io::Json* envs = io::find(fj, "envelopes"))
    for (const auto& e : *envs)
      if (const io::Json* se = io::find(e, "series"); se && se->is_array())
        for (const auto& x : *se) series[io::string_or(e, "condition", "")].push_back(x.get<std::string>());
  // the stability margin, per condition and sigma_3', in files whose peaks do not carry it
  std::map<std::pair<std::string, double>, double> margin;
  if (const io::Json* cm = io::find(fj, "case_means"))
    for (const auto& c : *cm)
      margin[{io::string_or(c, "condition", ""), io::number_or(c, "confining_pressure_eff_Pa", NAN)}] =
          io::number_or(c, "hydrate_stability_margin_Pa", NAN);
  std::vector<Peak> peaks;
  for (const auto& j : *table) {
    Peak p;
    p.name = io::string_or(j, "case", "");
    p.condition = io::string_or(j, "condition", "");
    p.sample = static_cast<int>(io::number_or(j, "sample", 1));
    p.series = series[p.condition];
    p.T = io::number_or(j, "T_K", NAN);
    p.P = io::number_or(j, "back_pressure_Pa", NAN);
    p.S = io::number_or(j, "S_Hb", NAN);
    p.s3 = io::number_or(j, "confining_pressure_eff_Pa", NAN);
    for (const auto& [k, m] : headline_fields()) p.*m = io::number_or(j, k, NAN);
    p.p_tot = io::number_or(j, "p_total_at_peak_minus_back_pressure_Pa", NAN);
    if (!io::find(j, "hydrate_stability_margin_Pa") && margin.count({p.condition, p.s3})) p.margin = margin[{p.condition, p.s3}];
    if (p.condition.empty() || std::isnan(p.q) || std::isnan(p.s3))
      throw Error(file + ": a peak without condition, peak_q_Pa or confining_pressure_eff_Pa");
    peaks.push_back(p);
  }
  return peaks;
}

// The fit settings of a published fits.json: its fit_settings, or (files written before they
// were kept) the defaults with its SR series and normaliser, if they give its q_max,c.
FitSettings published_fit_settings(const io::Json& fj, const std::string& file) {
  if (io::find(fj, "fit_settings")) return read_fit_settings(fj);
  FitSettings f;
  const io::Json* sr = io::find(fj, "santamarina_ruppel");
  if (!sr) return f;
  f.sr_series = io::string_or(*sr, "series", f.sr_series);
  f.sr_normaliser = io::string_or(*sr, "normaliser_n", f.sr_normaliser);
  const double qc = analysis::reference_q_maxc(f.qc_T_K, f.qc_back_pressure_Pa, f.hydrate_density, f.T_ratio_kelvin);
  const double published = io::number_or(*sr, "q_maxc_Pa", NAN);
  if (!(std::abs(qc - published) <= 1e-9 * std::abs(qc)))
    throw Error(fmt::format("{}: has no fit_settings, and its q_max,c ({:.6g} Pa) is not the default settings' ({:.6g} Pa): "
                            "cannot tell what it was fitted with", file, published, qc));
  return f;
}

}  // namespace

io::Json fit_campaign(const std::string& dir, const FitOptions& o) {
  const fs::path d(dir);
  const bool campaign = fs::exists(d / "manifest.json");
  const fs::path fits_file = d / "fits.json";
  if (!campaign && !fs::exists(fits_file))
    throw Error(dir + " has neither manifest.json (a campaign folder written by `mhbs campaign`) nor fits.json "
                      "(a published one, e.g. docs/table1)");
  if (!campaign && o.output.empty())
    throw Error(dir + " is a published folder (fits.json, no manifest.json): refit it into another folder with --output");
  const io::Json record = read_campaign_record(d);
  const io::Json published = campaign ? io::Json::object() : io::read_json(fits_file.string());
  FitSettings settings = campaign ? read_fit_settings(record) : published_fit_settings(published, fits_file.string());
  if (!o.sr_normaliser.empty()) settings.sr_normaliser = o.sr_normaliser;
  int skipped = 0;
  const std::vector<Peak> peaks = campaign ? read_peaks(d, skipped) : published_peaks(published, fits_file.string());
  if (!campaign) skipped = static_cast<int>(io::number_or(published, "unfinished_cases", 0));
  if (peaks.empty()) throw Error(dir + ": no finished cases to fit");
  const fs::path out_dir = o.output.empty() ? d : fs::path(o.output);
  fs::create_directories(out_dir);
  io::Json out = io::Json::object();
  // the folder's name, not its path: committed results must not name the machine they ran on
  const std::string name = fs::path(dir).lexically_normal().filename().string().empty()
                               ? fs::path(dir).lexically_normal().parent_path().filename().string()
                               : fs::path(dir).lexically_normal().filename().string();
  out["campaign"] = campaign ? name : io::string_or(published, "campaign", name);
  if (!o.output.empty()) out["refitted_from"] = name;
  out["finished_cases"] = static_cast<long>(peaks.size());
  out["unfinished_cases"] = skipped;
  std::map<int, int> samples;
  for (const auto& p : peaks) ++samples[p.sample];
  out["samples"] = static_cast<long>(samples.size());
  // the seeds say which samples these are, so a published fits.json pairs with a variant
  // on the same samples (analysis/compare_campaigns.py) without the campaign folder
  if (const io::Json* sd = io::find(campaign ? record : published, "sample_seeds")) out["sample_seeds"] = *sd;
  out["fit_settings"] = fit_settings_json(settings);
  FitsCsv csv(out_dir / "fits.csv");
  out["peaks"] = peaks_json(peaks);
  out["case_means"] = case_means_json(peaks, out_dir);
  out["envelopes"] = envelopes_json(peaks, csv);
  out["santamarina_ruppel"] = santamarina_ruppel_json(peaks, settings, csv);
  std::ofstream(out_dir / "fits.json") << io::dump(out) << "\n";
  return out;
}

std::string fits_text(const io::Json& j) {
  std::string out = fmt::format("fits of {}: {:g} finished cases ({:g} unfinished left out)\n", io::string_or(j, "campaign", "").c_str(),
                           io::number_or(j, "finished_cases", 0), io::number_or(j, "unfinished_cases", 0));
  if (io::number_or(j, "samples", 1) > 1)
    out += fmt::format("{:g} samples per case: values are means over the samples, +- their standard errors\n",
                       io::number_or(j, "samples", 1));
  out += "Mohr-Coulomb, q = p sin(phi) + c cos(phi) at the peaks (2D invariants):\n";
  out += fmt::format("  {:<16} {:>6}  {:<18} {:<20} {:<18} {:<20}\n", "condition", "points", "phi' [deg]", "c' [MPa]", "phi [deg]", "c [MPa]");
  auto pm = [](const io::Json* e, const char* v, const char* se, double k) {
    if (!e || !io::find(*e, v)) return std::string(e && io::find(*e, "error") ? "-" : "");
    const double x = io::number_or(*e, v, NAN) * k, s = io::number_or(*e, se, NAN) * k;
    return std::isnan(s) ? fmt::format("{:.3g}", x) : fmt::format("{:.3g} +- {:.2g}", x, s);
  };
  if (const io::Json* envs = io::find(j, "envelopes"))
    for (const auto& e : *envs) {
      const io::Json* ef = io::find(e, "effective");
      const io::Json* tt = io::find(e, "total");
      out += fmt::format("  {:<16} {:6g}  {:<18} {:<20} {:<18} {:<20}\n", io::string_or(e, "condition", "").c_str(), io::number_or(e, "points", 0),
                    pm(ef, "phi_deg", "se_phi_deg", 1).c_str(), pm(ef, "c_Pa", "se_c_Pa", 1e-6).c_str(),
                    pm(tt, "phi_deg", "se_phi_deg", 1).c_str(), pm(tt, "c_Pa", "se_c_Pa", 1e-6).c_str());
    }
  if (const io::Json* sr = io::find(j, "santamarina_ruppel")) {
    out += fmt::format("Santamarina-Ruppel ([M] eq. 30) over series '{}' ({:g} points, n = {}, q_max,c = {:.4g} MPa):\n",
                  io::string_or(*sr, "series", "").c_str(), io::number_or(*sr, "points", 0), io::string_or(*sr, "normaliser_n", "").c_str(),
                  io::number_or(*sr, "q_maxc_Pa", NAN) * 1e-6);
    if (io::find(*sr, "error")) out += "  not fitted: " + io::string_or(*sr, "error", "") + "\n";
    else
      out += fmt::format("  a = {:.3g} +- {:.2g}, b q_max,c = {:.3g} +- {:.2g} MPa, c = {:.3g} +- {:.2g}, R^2 = {:.3f}   "
                         "([M]: a = 0.18, b q_max,c = 0.916 MPa (0.08 x 11.45), c = 1.15)\n",
                         io::number_or(*sr, "a", NAN), io::number_or(*sr, "se_a", NAN),
                         io::number_or(*sr, "b_q_maxc_Pa", NAN) * 1e-6, io::number_or(*sr, "se_b_q_maxc_Pa", NAN) * 1e-6,
                         io::number_or(*sr, "c", NAN), io::number_or(*sr, "se_c", NAN), io::number_or(*sr, "r2", NAN));
  }
  return out;
}

}  // namespace mhbs::campaign
