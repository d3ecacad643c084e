#include "mhbs/io/vtk.hpp"

#include <charconv>

namespace mhbs::io {
namespace {

void num(std::string& out, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
  out += ' ';
}

void array1(std::string& out, const char* name, const std::vector<double>& v) {
  out += "<DataArray type=\"Float64\" Name=\"";
  out += name;
  out += "\" format=\"ascii\">\n";
  for (double x : v) num(out, x);
  out += "\n</DataArray>\n";
}

void array3(std::string& out, const char* name, const std::vector<double>& a,
            const std::vector<double>& b) {
  out += "<DataArray type=\"Float64\" Name=\"";
  out += name;
  out += "\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (size_t i = 0; i < a.size(); ++i) {
    num(out, a[i]);
    num(out, b[i]);
    out += "0 ";
  }
  out += "\n</DataArray>\n";
}

}  // namespace

std::string vtp_particles(const dem::Particles& p, const VtkLines* lines, const VtkScalars* extra) {
  const size_t n = p.size();
  const size_t nl = lines ? lines->pairs.size() : 0;
  std::string out;
  out.reserve(n * 200 + nl * 40);
  out += "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n";
  out += "<Piece NumberOfPoints=\"" + std::to_string(n) + "\" NumberOfVerts=\"" + std::to_string(n) +
         "\" NumberOfLines=\"" + std::to_string(nl) + "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  out += "<PointData Scalars=\"radius_m\" Vectors=\"velocity_m_s\">\n";
  array1(out, "radius_m", p.r);
  array3(out, "velocity_m_s", p.vx, p.vy);
  array1(out, "angular_velocity_rad_s", p.omega);
  array1(out, "rotation_rad", p.theta);
  array3(out, "fluid_force_N", p.ffx, p.ffy);
  if (extra)
    for (const auto& [name, v] : *extra) array1(out, name.c_str(), v);
  out += "</PointData>\n";
  if (nl) {
    out += "<CellData>\n";
    // Vertices come first in the cell list; give them 0 so the line scalar stays readable.
    std::vector<double> v(n, 0.0);
    v.insert(v.end(), lines->value.begin(), lines->value.end());
    array1(out, lines->value_name.c_str(), v);
    out += "</CellData>\n";
  }
  out += "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) {
    num(out, p.x[i]);
    num(out, p.y[i]);
    out += "0 ";
  }
  out += "\n</DataArray>\n</Points>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out += std::to_string(i) + " ";
  out += "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (size_t i = 0; i < n; ++i) out += std::to_string(i + 1) + " ";
  out += "\n</DataArray>\n</Verts>\n<Lines>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (size_t k = 0; k < nl; ++k)
    out += std::to_string(lines->pairs[k].first) + " " + std::to_string(lines->pairs[k].second) + " ";
  out += "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (size_t k = 0; k < nl; ++k) out += std::to_string(2 * (k + 1)) + " ";
  out += "\n</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  return out;
}

std::string vtr_fluid(const fluid::FluidModel& m) {
  const auto& g = m.grid();
  std::string out;
  out += "<?xml version=\"1.0\"?>\n<VTKFile type=\"RectilinearGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n";
  const std::string extent = "0 " + std::to_string(g.nx) + " 0 " + std::to_string(g.ny) + " 0 0";
  out += "<RectilinearGrid WholeExtent=\"" + extent + "\">\n<Piece Extent=\"" + extent + "\">\n";
  out += "<CellData Scalars=\"pressure_Pa\">\n";
  array1(out, "pressure_Pa", m.P);
  array1(out, "porosity", m.n);
  array1(out, "density_kg_m3", m.rho);
  array3(out, "velocity_m_s", m.ucx, m.ucy);
  out += "</CellData>\n<Coordinates>\n<DataArray type=\"Float64\" Name=\"x_m\" format=\"ascii\">\n";
  for (int i = 0; i <= g.nx; ++i) num(out, g.x0 + i * g.dx);
  out += "\n</DataArray>\n<DataArray type=\"Float64\" Name=\"y_m\" format=\"ascii\">\n";
  for (int j = 0; j <= g.ny; ++j) num(out, g.y0 + j * g.dy);
  out += "\n</DataArray>\n<DataArray type=\"Float64\" Name=\"z_m\" format=\"ascii\">\n0\n</DataArray>\n";
  out += "</Coordinates>\n</Piece>\n</RectilinearGrid>\n</VTKFile>\n";
  return out;
}

std::string vtp_dem(const dem::DemSystem& s) {
  const auto& pl = s.pairs();
  VtkLines lines;
  lines.value_name = "normal_force_N";
  std::vector<double> count(s.particles.size(), 0.0);
  for (size_t k = 0; k < pl.size(); ++k)
    if (pl.fn[k] > 0) {
      lines.pairs.emplace_back(pl.i[k], pl.j[k]);
      lines.value.push_back(pl.fn[k]);
      count[pl.i[k]] += 1;
      count[pl.j[k]] += 1;
    }
  const auto& wp = s.wall_pairs();
  for (size_t k = 0; k < wp.size(); ++k)
    if (wp.fn[k] > 0) count[wp.p[k]] += 1;
  VtkScalars extra{{"contacts", count}};
  return vtp_particles(s.particles, &lines, &extra);
}

std::string vtp_bonds(const dem::DemSystem& s) {
  VtkLines lines;
  lines.value_name = "bond_state";  // 0 intact, 1 tension, 2 compression, 3 shear
  for (const auto& b : s.bonds) {
    lines.pairs.emplace_back(b.i, b.j);
    lines.value.push_back(b.state);
  }
  return vtp_particles(s.particles, &lines);
}

}  // namespace mhbs::io
