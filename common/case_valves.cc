#include "case_valves.h"

#include "errors.h"

#include <fstream>
#include <sstream>

namespace heart
{
  namespace
  {
    /// The numbers of the DataArray after `marker` (the format write_valve_vtu writes).
    std::vector<double> data_array(const std::string &text, const std::string &marker, const std::string &file)
    {
      const std::size_t at = text.find(marker);
      const std::size_t begin = at == std::string::npos ? at : text.find('>', at + marker.size());
      const std::size_t end   = begin == std::string::npos ? begin : text.find("</DataArray>", begin);
      if (end == std::string::npos)
        throw InputError(file + ": no " + marker + " data (a valve surface as preprocess writes it)");
      std::istringstream  numbers(text.substr(begin + 1, end - begin - 1));
      std::vector<double> values;
      for (double v; numbers >> v;)
        values.push_back(v);
      return values;
    }

    std::vector<std::vector<std::string>> csv_rows(const std::string &file, std::size_t columns)
    {
      std::ifstream                         in(file);
      std::vector<std::vector<std::string>> rows;
      std::string                           line;
      std::getline(in, line); // header
      while (std::getline(in, line))
      {
        if (line.empty())
          continue;
        std::vector<std::string> cells;
        std::stringstream        row(line);
        for (std::string cell; std::getline(row, cell, ',');)
          cells.push_back(cell);
        if (cells.size() != columns)
          throw InputError(file + ": the row '" + line + "' has " + std::to_string(cells.size()) + " columns, not " +
                           std::to_string(columns));
        rows.push_back(cells);
      }
      return rows;
    }

    double number(const std::string &text, const std::string &file)
    {
      try
      {
        return std::stod(text);
      }
      catch (const std::exception &)
      {
        throw InputError(file + ": '" + text + "' is not a number");
      }
    }
  } // namespace

  void write_surface_vtu(const std::vector<Point3> &vertices, const std::vector<std::array<unsigned int, 3>> &triangles,
                         const std::vector<Point3> &displacement, const std::string &file)
  {
    std::ofstream out(file);
    if (!out)
      throw RunError("cannot write " + file);
    out.precision(17);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n<UnstructuredGrid>\n"
        << "<Piece NumberOfPoints=\"" << vertices.size() << "\" NumberOfCells=\"" << triangles.size()
        << "\">\n<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const Point3 &p : vertices)
      out << p[0] << " " << p[1] << " " << p[2] << "\n";
    out << "</DataArray></Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (const auto &t : triangles)
      out << t[0] << " " << t[1] << " " << t[2] << "\n";
    out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < triangles.size(); ++c)
      out << 3 * (c + 1) << "\n";
    out << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < triangles.size(); ++c)
      out << "5\n";
    out << "</DataArray>\n</Cells>\n";
    if (!displacement.empty())
    {
      out << "<PointData Vectors=\"displacement\">\n"
          << "<DataArray type=\"Float64\" Name=\"displacement\" NumberOfComponents=\"3\" format=\"ascii\">\n";
      for (const Point3 &d : displacement)
        out << d[0] << " " << d[1] << " " << d[2] << "\n";
      out << "</DataArray>\n</PointData>\n";
    }
    out << "</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  }

  void write_case_valves(const std::string &folder, const std::vector<ValveSurface> &valves)
  {
    if (valves.empty())
      return;
    std::ofstream list(folder + "/valves.csv");
    list << "name,surface,open_in_reference\n";
    for (const ValveSurface &v : valves)
    {
      std::vector<Point3> displacement;
      for (std::size_t i = 0; i < v.reference.size(); ++i)
        displacement.push_back({v.other[i][0] - v.reference[i][0], v.other[i][1] - v.reference[i][1],
                                v.other[i][2] - v.reference[i][2]});
      write_surface_vtu(v.reference, v.triangles, displacement, folder + "/valve_" + v.name + ".vtu");
      list << v.name << ",valve_" << v.name << ".vtu," << int(v.open_in_reference) << "\n";
    }
  }

  void write_control_volumes(const std::string &folder, const std::vector<CaseControlVolume> &volumes)
  {
    if (volumes.empty())
      return;
    std::ofstream out(folder + "/control_volumes.csv");
    out.precision(17);
    out << "name,x [m],y [m],z [m],radius [m]\n";
    for (const CaseControlVolume &v : volumes)
      out << v.name << "," << v.centre[0] << "," << v.centre[1] << "," << v.centre[2] << "," << v.radius << "\n";
  }

  std::vector<CaseValve> read_case_valves(const std::string &folder)
  {
    std::vector<CaseValve> valves;
    const std::string      list = folder + "/valves.csv";
    if (!std::ifstream(list))
      return valves;
    for (const auto &row : csv_rows(list, 3))
    {
      const std::string file = folder + "/" + row[1];
      std::ifstream     in(file);
      if (!in)
        throw InputError(list + ": the valve " + row[0] + "'s surface " + file + " does not exist");
      const std::string   text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      const auto          x = data_array(text, "<Points><DataArray", file), c = data_array(text, "Name=\"connectivity\"", file),
                 d = data_array(text, "Name=\"displacement\"", file);
      if (x.size() % 3 || c.size() % 3 || d.size() != x.size() || c.empty())
        throw InputError(file + ": the points, triangles and displacements do not match");
      // Γ(c) = Γ^closed + c d_k: a valve open in the reference is closed by its displacement.
      const bool open = row[2] == "1";
      CaseValve  v;
      v.name = row[0];
      for (std::size_t i = 0; i < x.size(); i += 3)
      {
        const Point3 X{x[i], x[i + 1], x[i + 2]}, D{d[i], d[i + 1], d[i + 2]};
        v.closed.vertices.push_back(open ? Point3{X[0] + D[0], X[1] + D[1], X[2] + D[2]} : X);
        v.opening.push_back(open ? Point3{-D[0], -D[1], -D[2]} : D);
      }
      for (std::size_t i = 0; i < c.size(); i += 3)
      {
        const std::array<unsigned int, 3> t{unsigned(c[i]), unsigned(c[i + 1]), unsigned(c[i + 2])};
        for (const unsigned int k : t)
          if (k >= v.opening.size())
            throw InputError(file + ": a triangle names the vertex " + std::to_string(k) + " of " +
                             std::to_string(v.opening.size()));
        v.closed.triangles.push_back(t);
      }
      valves.push_back(v);
    }
    return valves;
  }

  std::vector<CaseControlVolume> read_control_volumes(const std::string &folder)
  {
    std::vector<CaseControlVolume> volumes;
    const std::string              file = folder + "/control_volumes.csv";
    if (!std::ifstream(file))
      return volumes;
    for (const auto &row : csv_rows(file, 5))
    {
      const double r = number(row[4], file);
      if (!(r > 0))
        throw InputError(file + ": the control volume " + row[0] + " has the radius " + row[4] + " (must be > 0)");
      volumes.push_back({row[0], {number(row[1], file), number(row[2], file), number(row[3], file)}, r});
    }
    return volumes;
  }
} // namespace heart
