#include "tet_mesh.h"

#include "errors.h"

#include <gmsh.h>
#include <hdf5.h>

#include <algorithm>
#include <numeric>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <unordered_map>

namespace heart
{
  namespace
  {
    Point3 sub(const Point3 &a, const Point3 &b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
    double dot(const Point3 &a, const Point3 &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
    Point3 cross(const Point3 &a, const Point3 &b)
    {
      return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    }

    std::string format_point(const Point3 &p)
    {
      std::ostringstream s;
      s.precision(6);
      s << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
      return s.str();
    }

    Point3 centroid(const TetMesh &mesh, std::size_t cell)
    {
      Point3 c{0, 0, 0};
      for (unsigned int v : mesh.cells[cell])
        for (int d = 0; d < 3; ++d)
          c[d] += 0.25 * mesh.points[v][d];
      return c;
    }

    constexpr std::array<std::array<int, 2>, 6> tet_edges{{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}};

    std::array<unsigned int, 3> sorted(std::array<unsigned int, 3> f)
    {
      std::sort(f.begin(), f.end());
      return f;
    }
  } // namespace

  std::set<std::array<unsigned int, 3>> cell_faces(const TetMesh &mesh)
  {
    std::set<std::array<unsigned int, 3>> faces;
    for (const auto &c : mesh.cells)
      for (int skip = 0; skip < 4; ++skip)
      {
        std::array<unsigned int, 3> f;
        for (int i = 0, k = 0; i < 4; ++i)
          if (i != skip)
            f[k++] = c[i];
        faces.insert(sorted(f));
      }
    return faces;
  }

  std::unordered_map<std::size_t, unsigned int> read_gmsh_nodes(std::vector<Point3> &points)
  {
    std::vector<std::size_t> tags;
    std::vector<double>      coords, parametric;
    gmsh::model::mesh::getNodes(tags, coords, parametric);
    // gmsh lists nodes entity by entity (those of tagged faces first), not in the file's order.
    // In tag order, a mesh that write_msh wrote (tags 1..n) reads back with its own vertex
    // numbering, in which its case fields are stored.
    std::vector<std::size_t> order(tags.size());
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::sort(order.begin(), order.end(), [&tags](std::size_t a, std::size_t b) { return tags[a] < tags[b]; });
    std::unordered_map<std::size_t, unsigned int> index;
    for (const std::size_t i : order)
    {
      index[tags[i]] = points.size();
      points.push_back({coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]});
    }
    return index;
  }

  void TetMesh::scale(double factor)
  {
    for (Point3 &p : points)
      for (double &x : p)
        x *= factor;
  }

  double signed_volume(const TetMesh &mesh, std::size_t cell)
  {
    const auto  &c = mesh.cells[cell];
    const Point3 &o = mesh.points[c[0]];
    return dot(sub(mesh.points[c[1]], o), cross(sub(mesh.points[c[2]], o), sub(mesh.points[c[3]], o))) / 6.0;
  }

  bool contains(const TetMesh &mesh, const Point3 &x, double tolerance)
  {
    for (const auto &c : mesh.cells)
    {
      // The barycentric coordinates of x are the volumes of the tetrahedra with x in place of
      // each vertex, over the cell's volume.
      const Point3 &a = mesh.points[c[0]], &b = mesh.points[c[1]], &d = mesh.points[c[2]], &e = mesh.points[c[3]];
      const double volume = dot(sub(b, a), cross(sub(d, a), sub(e, a)));
      if (volume == 0)
        continue;
      const double l1 = dot(sub(x, a), cross(sub(d, a), sub(e, a))) / volume;
      const double l2 = dot(sub(b, a), cross(sub(x, a), sub(e, a))) / volume;
      const double l3 = dot(sub(b, a), cross(sub(d, a), sub(x, a))) / volume;
      if (std::min({l1, l2, l3, 1 - l1 - l2 - l3}) >= -tolerance)
        return true;
    }
    return false;
  }

  double mean_ratio(const TetMesh &mesh, std::size_t cell)
  {
    const double volume = signed_volume(mesh, cell);
    if (volume <= 0)
      return 0;
    double sum_l2 = 0;
    for (const auto &e : tet_edges)
    {
      const Point3 d = sub(mesh.points[mesh.cells[cell][e[0]]], mesh.points[mesh.cells[cell][e[1]]]);
      sum_l2 += dot(d, d);
    }
    return 12.0 * std::pow(3.0 * volume, 2.0 / 3.0) / sum_l2;
  }

  MeshStatistics statistics(const TetMesh &mesh)
  {
    MeshStatistics s;
    s.n_vertices = mesh.points.size();
    s.n_cells    = mesh.cells.size();
    s.h_min      = std::numeric_limits<double>::max();
    s.min_volume = std::numeric_limits<double>::max();
    // Every edge is counted once, so h_avg is the mean over edges, not over cell-edge pairs.
    std::set<std::pair<unsigned int, unsigned int>> edges;
    for (std::size_t c = 0; c < mesh.cells.size(); ++c)
    {
      for (const auto &e : tet_edges)
        edges.emplace(std::minmax(mesh.cells[c][e[0]], mesh.cells[c][e[1]]));
      const double v = signed_volume(mesh, c), q = mean_ratio(mesh, c);
      s.volume += v;
      if (v < s.min_volume)
        s.min_volume = v, s.min_volume_cell = c;
      if (q < s.worst_quality)
        s.worst_quality = q, s.worst_cell = c;
    }
    double sum = 0;
    for (const auto &[a, b] : edges)
    {
      const Point3 d = sub(mesh.points[a], mesh.points[b]);
      const double l = std::sqrt(dot(d, d));
      sum += l;
      s.h_min = std::min(s.h_min, l);
      s.h_max = std::max(s.h_max, l);
    }
    s.h_avg = edges.empty() ? 0 : sum / edges.size();
    return s;
  }

  std::string statistics_header()
  {
    char line[160];
    std::snprintf(line, sizeof line, "%-18s %9s %9s %9s %10s %10s %8s", "mesh", "h_min[mm]",
                  "h_avg[mm]", "h_max[mm]", "elements", "vertices", "quality");
    return line;
  }

  std::string statistics_row(const std::string &name, const MeshStatistics &s)
  {
    char line[160];
    std::snprintf(line, sizeof line, "%-18s %9.3f %9.3f %9.3f %10zu %10zu %8.3f", name.c_str(),
                  1e3 * s.h_min, 1e3 * s.h_avg, 1e3 * s.h_max, s.n_cells, s.n_vertices,
                  s.worst_quality);
    return line;
  }

  void validate(const TetMesh &mesh, const std::string &source, const MeshRequirements &required)
  {
    if (mesh.cells.empty())
      throw InputError(source + ": the mesh has no tetrahedra");
    const std::set<unsigned int> materials(mesh.materials.begin(), mesh.materials.end());
    const std::set<unsigned int> boundaries(mesh.face_ids.begin(), mesh.face_ids.end());
    auto list = [](const std::set<unsigned int> &s) {
      std::string out;
      for (unsigned int t : s)
        out += (out.empty() ? "" : ", ") + std::to_string(t);
      return out.empty() ? std::string("none") : out;
    };
    for (unsigned int m : required.materials)
      if (!materials.count(m))
        throw InputError(source + ": no cell has the required subdomain tag " + std::to_string(m) +
                         " (the mesh has subdomain tags " + list(materials) + ")");
    for (unsigned int b : required.boundaries)
      if (!boundaries.count(b))
        throw InputError(source + ": no face has the required boundary tag " + std::to_string(b) +
                         " (the mesh has boundary tags " + list(boundaries) + ")");
    for (std::size_t c = 0; c < mesh.cells.size(); ++c)
      for (unsigned int v : mesh.cells[c])
        if (v >= mesh.points.size())
          throw InputError(source + ": cell " + std::to_string(c) + " refers to vertex " +
                           std::to_string(v) + " of " + std::to_string(mesh.points.size()));
    const MeshStatistics s = statistics(mesh);
    if (s.min_volume <= 0)
      throw InputError(source + ": cell " + std::to_string(s.min_volume_cell) + " at " +
                       format_point(centroid(mesh, s.min_volume_cell)) +
                       " is inverted or flat (signed volume " + std::to_string(s.min_volume) + ")");
    if (s.worst_quality < required.min_quality)
      throw InputError(source + ": cell " + std::to_string(s.worst_cell) + " at " +
                       format_point(centroid(mesh, s.worst_cell)) + " is degenerate: mean-ratio quality " +
                       std::to_string(s.worst_quality) + " < " + std::to_string(required.min_quality));
    const std::set<std::array<unsigned int, 3>> faces = cell_faces(mesh);
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
      if (!faces.count(sorted(mesh.faces[f])))
        throw InputError(source + ": boundary triangle " + std::to_string(f) + " (tag " +
                         std::to_string(mesh.face_ids[f]) + ") is not a face of any cell");
  }

  TetMesh kuhn_box(unsigned int n, double size, const std::function<unsigned int(unsigned int, bool)> &face_id)
  {
    if (n == 0 || !(size > 0))
      throw std::invalid_argument("kuhn_box: needs n >= 1 and a positive size");
    TetMesh    m;
    const auto id = [n](unsigned int i, unsigned int j, unsigned int k) { return (k * (n + 1) + j) * (n + 1) + i; };
    // Exactly 0 and size on the faces, which the tagging below compares with.
    const auto coordinate = [n, size](unsigned int i) { return i == n ? size : size * i / n; };
    for (unsigned int k = 0; k <= n; ++k)
      for (unsigned int j = 0; j <= n; ++j)
        for (unsigned int i = 0; i <= n; ++i)
          m.points.push_back({coordinate(i), coordinate(j), coordinate(k)});
    // The six paths from a cube's corner 0 to its corner 7, one tetrahedron each.
    const unsigned int paths[6][2] = {{1, 3}, {1, 5}, {2, 3}, {2, 6}, {4, 5}, {4, 6}};
    for (unsigned int k = 0; k < n; ++k)
      for (unsigned int j = 0; j < n; ++j)
        for (unsigned int i = 0; i < n; ++i)
          for (const auto &path : paths)
          {
            const auto corner = [&](unsigned int c) { return id(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)); };
            m.cells.push_back({corner(0), corner(path[0]), corner(path[1]), corner(7)});
            if (signed_volume(m, m.cells.size() - 1) < 0)
              std::swap(m.cells.back()[1], m.cells.back()[2]);
            m.materials.push_back(1);
          }
    // A cell face is a boundary face when its three vertices share a coordinate at 0 or size.
    for (const auto &c : m.cells)
      for (unsigned int skip = 0; skip < 4; ++skip)
      {
        std::array<unsigned int, 3> f;
        for (unsigned int v = 0, k = 0; v < 4; ++v)
          if (v != skip)
            f[k++] = c[v];
        for (unsigned int axis = 0; axis < 3; ++axis)
          for (const bool at_max : {false, true})
          {
            const double x = at_max ? size : 0.0;
            if (m.points[f[0]][axis] == x && m.points[f[1]][axis] == x && m.points[f[2]][axis] == x)
            {
              m.faces.push_back(f);
              m.face_ids.push_back(face_id(axis, at_max));
            }
          }
      }
    return m;
  }

  TetMesh submesh(const TetMesh &mesh, const std::function<bool(unsigned int)> &keep_material,
                  std::vector<unsigned int> *global_vertex)
  {
    constexpr unsigned int none = std::numeric_limits<unsigned int>::max();
    std::vector<unsigned int> local(mesh.points.size(), none);
    TetMesh                   out;
    for (std::size_t c = 0; c < mesh.cells.size(); ++c)
    {
      if (!keep_material(mesh.materials[c]))
        continue;
      std::array<unsigned int, 4> cell;
      for (int i = 0; i < 4; ++i)
      {
        unsigned int &l = local[mesh.cells[c][i]];
        if (l == none)
        {
          l = out.points.size();
          out.points.push_back(mesh.points[mesh.cells[c][i]]);
          if (global_vertex)
            global_vertex->push_back(mesh.cells[c][i]);
        }
        cell[i] = l;
      }
      out.cells.push_back(cell);
      out.materials.push_back(mesh.materials[c]);
    }
    // A face belongs to the submesh only if it is a face of one of its cells, not merely if its
    // vertices are in it (a triangle can span three vertices of a thin region without being a face).
    const std::set<std::array<unsigned int, 3>> faces = cell_faces(out);
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    {
      std::array<unsigned int, 3> face;
      bool                        inside = true;
      for (int i = 0; i < 3; ++i)
        inside = inside && (face[i] = local[mesh.faces[f][i]]) != none;
      if (inside && faces.count(sorted(face)))
      {
        out.faces.push_back(face);
        out.face_ids.push_back(mesh.face_ids[f]);
      }
    }
    return out;
  }

  std::vector<unsigned int> face_vertices(const TetMesh &mesh, unsigned int id)
  {
    std::set<unsigned int> v;
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
      if (mesh.face_ids[f] == id)
        v.insert(mesh.faces[f].begin(), mesh.faces[f].end());
    return {v.begin(), v.end()};
  }

  std::unordered_map<unsigned int, unsigned int> check_conforming(const TetMesh &a, const std::string &a_source,
                                                                  const TetMesh &b, const std::string &b_source,
                                                                  unsigned int interface_id, double tol)
  {
    // Vertices of the interface, hashed on a grid of cell size 4 tol, so that a match is
    // searched among the 27 neighbouring buckets only.
    const std::vector<unsigned int> va = face_vertices(a, interface_id), vb = face_vertices(b, interface_id);
    const std::string            names = a_source + " and " + b_source;
    if (va.empty() || vb.empty())
      throw InputError(names + ": no face tagged " + std::to_string(interface_id) + " (Σ) in " +
                       (va.empty() ? a_source : b_source));
    const double cell = 4 * tol;
    auto key = [cell](const Point3 &p, int dx, int dy, int dz) {
      const auto i = std::int64_t(std::floor(p[0] / cell)) + dx, j = std::int64_t(std::floor(p[1] / cell)) + dy,
                 k = std::int64_t(std::floor(p[2] / cell)) + dz;
      return (i * 73856093) ^ (j * 19349663) ^ (k * 83492791);
    };
    std::unordered_multimap<std::int64_t, unsigned int> grid;
    for (unsigned int v : vb)
      grid.emplace(key(b.points[v], 0, 0, 0), v);
    std::unordered_map<unsigned int, unsigned int> a_to_b;
    for (unsigned int v : va)
    {
      unsigned int match = std::numeric_limits<unsigned int>::max();
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz)
          {
            auto range = grid.equal_range(key(a.points[v], dx, dy, dz));
            for (auto it = range.first; it != range.second; ++it)
            {
              const Point3 d = sub(a.points[v], b.points[it->second]);
              if (dot(d, d) <= tol * tol)
                match = it->second;
            }
          }
      if (match == std::numeric_limits<unsigned int>::max())
        throw InputError(names + ": the meshes do not conform on Σ: vertex " +
                         format_point(a.points[v]) + " of " + a_source + " has no vertex of " +
                         b_source + " within " + std::to_string(tol));
      a_to_b[v] = match;
    }
    if (va.size() != vb.size())
      throw InputError(names + ": the meshes do not conform on Σ: " + std::to_string(va.size()) +
                       " interface vertices against " + std::to_string(vb.size()));
    std::set<std::array<unsigned int, 3>> b_faces;
    for (std::size_t f = 0; f < b.faces.size(); ++f)
      if (b.face_ids[f] == interface_id)
        b_faces.insert(sorted(b.faces[f]));
    for (std::size_t f = 0; f < a.faces.size(); ++f)
      if (a.face_ids[f] == interface_id &&
          !b_faces.count(sorted({a_to_b[a.faces[f][0]], a_to_b[a.faces[f][1]], a_to_b[a.faces[f][2]]})))
        throw InputError(names + ": the meshes do not conform on Σ: the triangle at " +
                         format_point(a.points[a.faces[f][0]]) + " of " + a_source +
                         " is not a triangle of " + b_source);
    return a_to_b;
  }

  void write_msh(const TetMesh &mesh, const std::string &file)
  {
    std::ofstream out(file);
    if (!out)
      throw RunError("cannot write " + file);
    out.precision(17);
    out << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n" << mesh.points.size() << "\n";
    for (std::size_t i = 0; i < mesh.points.size(); ++i)
      out << i + 1 << " " << mesh.points[i][0] << " " << mesh.points[i][1] << " " << mesh.points[i][2] << "\n";
    out << "$EndNodes\n$Elements\n" << mesh.faces.size() + mesh.cells.size() << "\n";
    std::size_t id = 1;
    // Element type 2 is the 3-node triangle, 4 the 4-node tetrahedron; tags: physical, entity.
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
      out << id++ << " 2 2 " << mesh.face_ids[f] << " " << mesh.face_ids[f] << " " << mesh.faces[f][0] + 1
          << " " << mesh.faces[f][1] + 1 << " " << mesh.faces[f][2] + 1 << "\n";
    for (std::size_t c = 0; c < mesh.cells.size(); ++c)
      out << id++ << " 4 2 " << mesh.materials[c] << " " << mesh.materials[c] << " " << mesh.cells[c][0] + 1
          << " " << mesh.cells[c][1] + 1 << " " << mesh.cells[c][2] + 1 << " " << mesh.cells[c][3] + 1 << "\n";
    out << "$EndElements\n";
    if (!out)
      throw RunError("writing " + file + " failed");
  }

  void write_vtu(const TetMesh &mesh, const std::string &file, const std::vector<PointField> &fields)
  {
    std::ofstream out(file);
    if (!out)
      throw RunError("cannot write " + file);
    out.precision(9);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n<UnstructuredGrid>\n"
        << "<Piece NumberOfPoints=\"" << mesh.points.size() << "\" NumberOfCells=\"" << mesh.cells.size() << "\">\n"
        << "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const Point3 &p : mesh.points)
      out << p[0] << " " << p[1] << " " << p[2] << "\n";
    out << "</DataArray></Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (const auto &c : mesh.cells)
      out << c[0] << " " << c[1] << " " << c[2] << " " << c[3] << "\n";
    out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < mesh.cells.size(); ++c)
      out << 4 * (c + 1) << "\n";
    out << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < mesh.cells.size(); ++c)
      out << "10\n";
    out << "</DataArray>\n</Cells>\n<CellData Scalars=\"material\">\n"
        << "<DataArray type=\"Int32\" Name=\"material\" format=\"ascii\">\n";
    for (unsigned int m : mesh.materials)
      out << m << "\n";
    out << "</DataArray>\n</CellData>\n<PointData>\n";
    for (const PointField &f : fields)
    {
      out << "<DataArray type=\"Float64\" Name=\"" << f.name << "\" NumberOfComponents=\"" << f.components
          << "\" format=\"ascii\">\n";
      for (std::size_t i = 0; i < f.values.size(); ++i)
        out << f.values[i] << ((i + 1) % f.components ? " " : "\n");
      out << "</DataArray>\n";
    }
    out << "</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
    if (!out)
      throw RunError("writing " + file + " failed");
  }

  std::map<unsigned int, unsigned int> parse_tag_map(const std::string &text, const std::string &key)
  {
    std::map<unsigned int, unsigned int> map;
    std::stringstream                    items(text);
    std::string                          item;
    while (std::getline(items, item, ','))
    {
      if (item.find_first_not_of(" \t") == std::string::npos)
        continue;
      unsigned int from = 0, to = 0;
      char         colon = 0;
      std::stringstream entry(item);
      if (!(entry >> from >> colon >> to) || colon != ':' || !(entry >> std::ws).eof())
        throw InputError("", key, text, "each entry must read 'file tag:our tag', e.g. '7:1, 8:2'");
      map[from] = to;
    }
    return map;
  }

  namespace
  {
    unsigned int mapped(const std::map<unsigned int, unsigned int> &tag_map, unsigned int tag)
    {
      const auto it = tag_map.find(tag);
      return it == tag_map.end() ? tag : it->second;
    }

    TetMesh read_msh(const std::string &file, const std::map<unsigned int, unsigned int> &tag_map)
    {
      // A session of its own: never call this while a gmsh model is being built.
      gmsh::initialize();
      gmsh::option::setNumber("General.Terminal", 0);
      TetMesh mesh;
      try
      {
        gmsh::open(file);
        const auto index = read_gmsh_nodes(mesh.points);
        gmsh::vectorpair groups;
        gmsh::model::getPhysicalGroups(groups);
        for (const auto &[dim, group] : groups)
        {
          if (dim != 2 && dim != 3)
            continue;
          std::vector<int> entities;
          gmsh::model::getEntitiesForPhysicalGroup(dim, group, entities);
          for (int entity : entities)
          {
            std::vector<std::size_t> element_tags, nodes;
            gmsh::model::mesh::getElementsByType(dim == 3 ? 4 : 2, element_tags, nodes, entity);
            const unsigned int n = dim == 3 ? 4 : 3;
            for (std::size_t e = 0; e < element_tags.size(); ++e)
            {
              if (dim == 3)
              {
                mesh.cells.push_back({index.at(nodes[4 * e]), index.at(nodes[4 * e + 1]),
                                      index.at(nodes[4 * e + 2]), index.at(nodes[4 * e + 3])});
                mesh.materials.push_back(mapped(tag_map, group));
              }
              else
              {
                mesh.faces.push_back({index.at(nodes[n * e]), index.at(nodes[n * e + 1]), index.at(nodes[n * e + 2])});
                mesh.face_ids.push_back(mapped(tag_map, group));
              }
            }
          }
        }
      }
      catch (const std::exception &e)
      {
        gmsh::finalize();
        throw InputError(file + ": gmsh cannot read it: " + e.what());
      }
      gmsh::finalize();
      if (mesh.cells.empty())
        throw InputError(file + ": no tetrahedron in a 3D physical group (tag the volumes with "
                                "physical groups; their ids become the subdomain tags)");
      return mesh;
    }

    // --- VTU: the subset of the XML format that tools write without compression ---------------

    std::string attribute(const std::string &tag, const std::string &name)
    {
      const std::string key = " " + name + "=\"";
      const auto        at  = tag.find(key);
      if (at == std::string::npos)
        return "";
      const auto start = at + key.size();
      return tag.substr(start, tag.find('"', start) - start);
    }

    std::vector<unsigned char> base64_decode(const std::string &text)
    {
      static const std::string alphabet =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
      std::vector<unsigned char> out;
      unsigned int               buffer = 0, bits = 0;
      for (char c : text)
      {
        const auto v = alphabet.find(c);
        if (v == std::string::npos)
          continue; // padding and white space
        buffer = (buffer << 6) | unsigned(v);
        bits += 6;
        if (bits >= 8)
        {
          bits -= 8;
          out.push_back((buffer >> bits) & 0xff);
        }
      }
      return out;
    }

    struct VtuArray
    {
      std::string         name, type;
      std::vector<double> values;
    };

    template <typename T>
    void append_binary(const unsigned char *data, std::size_t bytes, std::vector<double> &values)
    {
      for (std::size_t i = 0; i + sizeof(T) <= bytes; i += sizeof(T))
      {
        T v;
        std::copy(data + i, data + i + sizeof(T), reinterpret_cast<unsigned char *>(&v));
        values.push_back(double(v));
      }
    }

    void decode_binary(const std::string &file, const std::string &body, const std::string &header_type,
                       VtuArray &array)
    {
      const auto        raw    = base64_decode(body);
      const std::size_t header = header_type == "UInt64" ? 8 : 4;
      if (raw.size() < header)
        throw InputError(file + ": DataArray '" + array.name + "': truncated base64 data");
      const unsigned char *data = raw.data() + header;
      const std::size_t    n    = raw.size() - header;
      const std::string   &t    = array.type;
      if (t == "Float64") append_binary<double>(data, n, array.values);
      else if (t == "Float32") append_binary<float>(data, n, array.values);
      else if (t == "Int64") append_binary<std::int64_t>(data, n, array.values);
      else if (t == "UInt64") append_binary<std::uint64_t>(data, n, array.values);
      else if (t == "Int32") append_binary<std::int32_t>(data, n, array.values);
      else if (t == "UInt32") append_binary<std::uint32_t>(data, n, array.values);
      else if (t == "UInt8") append_binary<std::uint8_t>(data, n, array.values);
      else if (t == "Int8") append_binary<std::int8_t>(data, n, array.values);
      else
        throw InputError(file + ": DataArray '" + array.name + "' has unsupported type " + t);
    }

    std::vector<VtuArray> read_vtu_arrays(const std::string &file)
    {
      std::ifstream in(file);
      if (!in)
        throw InputError(file + ": cannot open the mesh file");
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (text.find("compressor=") != std::string::npos)
        throw InputError(file + ": compressed VTU is not supported; write it uncompressed (ASCII or "
                                "binary without a compressor), e.g. ParaView 'Save Data' with compression off");
      const auto file_tag_end = text.find('>', text.find("<VTKFile"));
      const std::string header_type = attribute(text.substr(0, file_tag_end), "header_type");
      std::vector<VtuArray> arrays;
      for (std::size_t at = text.find("<DataArray"); at != std::string::npos; at = text.find("<DataArray", at + 1))
      {
        const auto        tag_end = text.find('>', at);
        const std::string tag     = text.substr(at, tag_end - at);
        const auto        close   = text.find("</DataArray>", tag_end);
        VtuArray          array{attribute(tag, "Name"), attribute(tag, "type"), {}};
        const std::string format = attribute(tag, "format");
        const std::string body   = text.substr(tag_end + 1, close - tag_end - 1);
        if (format == "ascii")
        {
          std::istringstream values(body);
          for (double v; values >> v;)
            array.values.push_back(v);
        }
        else if (format == "binary")
          decode_binary(file, body, header_type, array);
        else
          throw InputError(file + ": DataArray '" + array.name + "' has format '" + format +
                           "'; only ascii and inline binary (base64) VTU are read");
        arrays.push_back(std::move(array));
      }
      return arrays;
    }

    TetMesh read_vtu(const std::string &file, const std::map<unsigned int, unsigned int> &tag_map,
                     const std::string &tag_array)
    {
      const std::vector<VtuArray> arrays = read_vtu_arrays(file);
      auto find = [&](const std::string &name, bool by_position_points) -> const VtuArray & {
        for (const VtuArray &a : arrays)
          if (a.name == name || (by_position_points && a.name.empty()))
            return a;
        throw InputError(file + ": the VTU file has no DataArray '" + name + "'");
      };
      // The points array is the first one, named or not.
      const VtuArray &points = arrays.empty() ? find("Points", false) : arrays.front();
      const VtuArray &conn = find("connectivity", false), &offsets = find("offsets", false),
                     &types = find("types", false), &tags = find(tag_array, false);
      TetMesh         mesh;
      for (std::size_t i = 0; i + 2 < points.values.size(); i += 3)
        mesh.points.push_back({points.values[i], points.values[i + 1], points.values[i + 2]});
      if (tags.values.size() != types.values.size() || offsets.values.size() != types.values.size())
        throw InputError(file + ": cell data '" + tag_array + "' has " + std::to_string(tags.values.size()) +
                         " values for " + std::to_string(types.values.size()) + " cells");
      std::size_t begin = 0;
      for (std::size_t c = 0; c < types.values.size(); ++c)
      {
        const std::size_t end  = std::size_t(offsets.values[c]);
        const int         type = int(types.values[c]);
        const unsigned    tag  = mapped(tag_map, unsigned(tags.values[c]));
        auto vertex = [&](std::size_t k) { return unsigned(conn.values.at(begin + k)); };
        if (type == 10 && end - begin == 4) // VTK_TETRA
        {
          mesh.cells.push_back({vertex(0), vertex(1), vertex(2), vertex(3)});
          mesh.materials.push_back(tag);
        }
        else if (type == 5 && end - begin == 3) // VTK_TRIANGLE: a tagged boundary face
        {
          mesh.faces.push_back({vertex(0), vertex(1), vertex(2)});
          mesh.face_ids.push_back(tag);
        }
        else if (type != 1 && type != 3) // vertices and lines carry no tag we use
          throw InputError(file + ": cell " + std::to_string(c) + " has VTK type " + std::to_string(type) +
                           "; only linear tetrahedra (10) and triangles (5) are read");
        begin = end;
      }
      return mesh;
    }
  } // namespace

  TetMesh read_mesh(const std::string &file, const std::map<unsigned int, unsigned int> &tag_map,
                    const std::string &tag_array)
  {
    if (!std::ifstream(file))
      throw InputError(file + ": the mesh file does not exist or cannot be read");
    const auto dot_at = file.rfind('.');
    const std::string extension = dot_at == std::string::npos ? "" : file.substr(dot_at);
    if (extension == ".msh")
      return read_msh(file, tag_map);
    if (extension == ".vtu")
      return read_vtu(file, tag_map, tag_array);
    throw InputError(file + ": unknown mesh format '" + extension + "' (use .msh or .vtu)");
  }

  namespace
  {
    void check_h5(herr_t status, const std::string &what)
    {
      if (status < 0)
        throw RunError("HDF5: " + what + " failed");
    }
  } // namespace

  void write_fields(const std::string &file, const std::vector<PointField> &fields)
  {
    const hid_t h5 = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (h5 < 0)
      throw RunError("cannot create " + file);
    // Without the datasets' modification times, the same fields give the same bytes: a restart
    // compares a case folder built again with the run's (scripts/launcher.py).
    const hid_t properties = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(properties, false);
    for (const PointField &f : fields)
    {
      const hsize_t dims[2] = {f.values.size() / f.components, f.components};
      const hid_t   space   = H5Screate_simple(2, dims, nullptr);
      const hid_t   set     = H5Dcreate2(h5, f.name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, properties, H5P_DEFAULT);
      check_h5(set < 0 ? -1 : H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, f.values.data()),
               "writing " + f.name + " to " + file);
      H5Dclose(set);
      H5Sclose(space);
    }
    H5Pclose(properties);
    H5Fclose(h5);
  }

  PointField read_field(const std::string &file, const std::string &name, std::size_t n_vertices)
  {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); // our own messages instead of HDF5's stack dump
    const hid_t h5 = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (h5 < 0)
      throw InputError(file + ": cannot open the field file");
    const hid_t set = H5Dopen2(h5, name.c_str(), H5P_DEFAULT);
    if (set < 0)
    {
      H5Fclose(h5);
      throw InputError(file + ": no field '" + name + "'");
    }
    const hid_t space = H5Dget_space(set);
    hsize_t     dims[2] = {0, 1};
    H5Sget_simple_extent_dims(space, dims, nullptr);
    PointField field{name, unsigned(dims[1]), std::vector<double>(dims[0] * dims[1])};
    const herr_t status = dims[0] == n_vertices
                            ? H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, field.values.data())
                            : 0;
    H5Sclose(space);
    H5Dclose(set);
    H5Fclose(h5);
    if (dims[0] != n_vertices)
      throw InputError(file + ": field '" + name + "' has " + std::to_string(dims[0]) +
                       " vertices; the mesh has " + std::to_string(n_vertices));
    check_h5(status, "reading " + name + " from " + file);
    return field;
  }

  bool has_field(const std::string &file, const std::string &name)
  {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t h5 = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (h5 < 0)
      throw InputError(file + ": cannot open the field file");
    const htri_t found = H5Lexists(h5, name.c_str(), H5P_DEFAULT);
    H5Fclose(h5);
    return found > 0;
  }
} // namespace heart
