// Mesh repair with CGAL Polygon Mesh Processing (docs/formats.md, "Mesh repair"). The only
// translation unit that includes CGAL: it takes minutes to compile.
#include "models/mesh_repair.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/internal/Snapping/snap.h>
#include <CGAL/Polygon_mesh_processing/intersection.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <numeric>
#include <sstream>

#include "models/error.h"
#include "models/winding_number.h"

namespace cmg {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using ExactKernel = CGAL::Exact_predicates_exact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using ExactMesh = CGAL::Surface_mesh<ExactKernel::Point_3>;
using Triangle = std::array<std::size_t, 3>;

// Connected components of a mesh through shared vertices (union-find), without CGAL.
std::size_t count_components(const Mesh& mesh) {
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : mesh.triangles) {
    parent[find(t[0])] = find(t[1]);
    parent[find(t[1])] = find(t[2]);
  }
  std::size_t roots = 0;
  for (std::size_t v = 0; v < parent.size(); ++v) roots += find(static_cast<int>(v)) == int(v);
  return roots;
}

Eigen::Vector3d normal_of(const std::vector<Kernel::Point_3>& p, const Triangle& t) {
  auto e = [&](std::size_t i) { return Eigen::Vector3d(p[i].x(), p[i].y(), p[i].z()); };
  return (e(t[1]) - e(t[0])).cross(e(t[2]) - e(t[0]));
}

bool has_border(const SurfaceMesh& mesh) {
  for (const auto h : mesh.halfedges())
    if (mesh.is_border(h)) return true;
  return false;
}

// Border vertices move at most min(tolerance, half their shortest edge): snapping joins the
// near-coincident rims of a gap but never collapses an edge.
std::size_t snap_and_stitch(SurfaceMesh& mesh, double tolerance, std::size_t& stitched) {
  auto limit = get(CGAL::dynamic_vertex_property_t<double>(), mesh);
  for (const auto v : mesh.vertices()) {
    double shortest = tolerance;
    for (const auto h : CGAL::halfedges_around_target(v, mesh))
      shortest = std::min(shortest, 0.5 * std::sqrt(CGAL::to_double(CGAL::squared_distance(
                                              mesh.point(mesh.source(h)), mesh.point(v)))));
    put(limit, v, shortest);
  }
  const std::size_t snapped = PMP::experimental::snap_borders(mesh, limit);
  stitched += PMP::stitch_borders(mesh);
  return snapped;
}

// Closes every boundary cycle whose perimeter is at most `longest` with a flat patch
// (triangulate_hole: minimal-area triangulation of the cycle).
void fill_small_holes(SurfaceMesh& mesh, double longest, MeshRepairReport& repair) {
  std::vector<SurfaceMesh::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(mesh, std::back_inserter(cycles));
  for (const auto start : cycles) {
    double perimeter = 0.0;
    auto h = start;
    do {
      perimeter += std::sqrt(CGAL::to_double(
          CGAL::squared_distance(mesh.point(mesh.source(h)), mesh.point(mesh.target(h)))));
      h = mesh.next(h);
    } while (h != start);
    if (perimeter > longest) continue;
    std::vector<SurfaceMesh::Face_index> patch;
    PMP::triangulate_hole(mesh, start, std::back_inserter(patch));
    if (patch.empty()) continue;
    ++repair.filled_holes;
    repair.hole_triangles += patch.size();
  }
}

// One connected component as a soup, with which of its faces the soup orientation flipped.
struct Component {
  SurfaceMesh mesh;
  std::vector<bool> flipped;
  bool closed = false;
};

std::vector<Component> split_components(SurfaceMesh& mesh, const std::string& source) {
  PMP::triangulate_faces(mesh);  // snapping may leave a split border face as a polygon
  // Stitching can pinch two fans of faces into one vertex; a soup with such a vertex is not a
  // polygon mesh (fuzz regression mesh_off/pinched_vertex_after_stitching.off).
  PMP::duplicate_non_manifold_vertices(mesh);
  const auto face_flipped = mesh.property_map<SurfaceMesh::Face_index, bool>("f:flipped").first;
  auto component_of = mesh.add_property_map<SurfaceMesh::Face_index, std::size_t>("f:cc").first;
  const std::size_t count = PMP::connected_components(mesh, component_of);
  std::vector<std::vector<Kernel::Point_3>> points(count);
  std::vector<std::vector<Triangle>> triangles(count);
  std::vector<Component> parts(count);
  std::vector<std::size_t> local(mesh.number_of_vertices() + mesh.number_of_removed_vertices(),
                                 SIZE_MAX);
  std::vector<std::size_t> owner(local.size(), SIZE_MAX);
  for (const auto f : mesh.faces()) {
    const std::size_t c = component_of[f];
    Triangle t{};
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      if (owner[v] != c) {
        owner[v] = c;
        local[v] = points[c].size();
        points[c].push_back(mesh.point(v));
      }
      t[k++] = local[v];
    }
    triangles[c].push_back(t);
    parts[c].flipped.push_back(face_flipped[f]);
  }
  for (std::size_t c = 0; c < count; ++c) {
    if (!PMP::is_polygon_soup_a_polygon_mesh(triangles[c]))
      throw InputError("mesh " + source +
                       ": a connected component cannot be made a surface by repair");
    PMP::polygon_soup_to_polygon_mesh(points[c], triangles[c], parts[c].mesh);
    parts[c].closed = !has_border(parts[c].mesh);
  }
  return parts;
}

// Signed volume against the bounding-box centre (origin-independent for a closed surface and a
// fair orientation measure for an open one).
double signed_volume(const SurfaceMesh& mesh) {
  const CGAL::Bbox_3 box = PMP::bbox(mesh);
  const Eigen::Vector3d o((box.xmin() + box.xmax()) / 2, (box.ymin() + box.ymax()) / 2,
                          (box.zmin() + box.zmax()) / 2);
  double v = 0.0;
  for (const auto f : mesh.faces()) {
    std::array<Eigen::Vector3d, 3> p;
    int k = 0;
    for (const auto u : CGAL::vertices_around_face(mesh.halfedge(f), mesh))
      p[k++] = Eigen::Vector3d(mesh.point(u).x(), mesh.point(u).y(), mesh.point(u).z()) - o;
    v += p[0].dot(p[1].cross(p[2])) / 6.0;
  }
  return v;
}

ExactMesh to_exact(const SurfaceMesh& mesh) {
  ExactMesh out;
  CGAL::copy_face_graph(mesh, out);
  return out;
}

template <class AnyMesh>
void append(const AnyMesh& mesh, Mesh& out) {
  std::vector<int> index(mesh.number_of_vertices() + mesh.number_of_removed_vertices(), -1);
  for (const auto v : mesh.vertices()) {
    index[v] = static_cast<int>(out.vertices.size());
    const auto& p = mesh.point(v);
    out.vertices.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()),
                              CGAL::to_double(p.z()));
  }
  for (const auto f : mesh.faces()) {
    Eigen::Vector3i t;
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) t[k++] = index[v];
    out.triangles.push_back(t);
  }
}

// Unites every group of overlapping closed shells (touching, intersecting or nested) with exact
// corefinement: the result has no face inside the union.
// Corefinement's own preconditions beyond closed and self-intersection-free: a valid halfedge
// structure, no degenerate triangle and no two vertices at one point. Fuzzed surfaces that broke
// one of them made it assert, loop forever or crash; such shells are not united.
bool can_corefine(const ExactMesh& mesh) {
  if (!CGAL::is_valid_polygon_mesh(mesh)) return false;
  for (const auto f : mesh.faces())
    if (PMP::is_degenerate_triangle_face(f, mesh)) return false;
  std::vector<ExactKernel::Point_3> points;
  points.reserve(mesh.number_of_vertices());
  for (const auto v : mesh.vertices()) points.push_back(mesh.point(v));
  std::sort(points.begin(), points.end());
  return std::adjacent_find(points.begin(), points.end()) == points.end();
}

// Whether no corner of a triangle lies on the plane of a triangle of the other shell that it
// meets (touching vertices, coplanar faces). Corefinement is meant to handle such contacts, but on
// fuzzed surfaces it walked around a vertex forever in two of them (CGAL 5.5,
// append_patches_to_triangle_mesh); such shells are not united. Edges crossing edges, as in two
// overlapping boxes, are left to it.
bool meet_in_general_position(const ExactMesh& a, const ExactMesh& b) {
  using Face = ExactMesh::Face_index;
  using FaceBox = CGAL::Box_intersection_d::Box_with_info_d<double, 3, Face>;
  using Point = ExactKernel::Point_3;
  auto corners = [](const ExactMesh& m, Face f) {
    std::array<Point, 3> p;
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(m.halfedge(f), m)) p[k++ % 3] = m.point(v);
    return p;
  };
  auto boxes_of = [&](const ExactMesh& m) {
    std::vector<FaceBox> boxes;
    boxes.reserve(m.number_of_faces());
    for (const Face f : m.faces()) {
      const auto p = corners(m, f);
      boxes.emplace_back(p[0].bbox() + p[1].bbox() + p[2].bbox(), f);
    }
    return boxes;
  };
  std::vector<FaceBox> boxes_a = boxes_of(a), boxes_b = boxes_of(b);
  bool general = true;
  CGAL::box_intersection_d(boxes_a.begin(), boxes_a.end(), boxes_b.begin(), boxes_b.end(),
                           [&](const FaceBox& x, const FaceBox& y) {
                             if (!general) return;
                             const auto p = corners(a, x.info()), q = corners(b, y.info());
                             if (!CGAL::do_intersect(ExactKernel::Triangle_3(p[0], p[1], p[2]),
                                                     ExactKernel::Triangle_3(q[0], q[1], q[2])))
                               return;
                             for (int i = 0; i < 3; ++i)
                               if (CGAL::orientation(q[0], q[1], q[2], p[i]) == CGAL::COPLANAR ||
                                   CGAL::orientation(p[0], p[1], p[2], q[i]) == CGAL::COPLANAR)
                                 general = false;
                           });
  return general;
}

std::vector<ExactMesh> unite_shells(std::vector<ExactMesh> pending, MeshRepairReport& repair) {
  std::vector<ExactMesh> done;
  while (!pending.empty()) {
    ExactMesh current = std::move(pending.back());
    pending.pop_back();
    for (bool merged = true; merged;) {
      merged = false;
      for (std::size_t i = 0; i < done.size(); ++i) {
        if (!CGAL::do_overlap(PMP::bbox(current), PMP::bbox(done[i]))) continue;
        if (!PMP::do_intersect(current, done[i],
                               CGAL::parameters::do_overlap_test_of_bounded_sides(true),
                               CGAL::parameters::do_overlap_test_of_bounded_sides(true)))
          continue;
        if (!can_corefine(current) || !can_corefine(done[i]) ||
            !meet_in_general_position(current, done[i])) {
          ++repair.failed_unions;
          continue;
        }
        ExactMesh united;
        ExactMesh a = current, b = done[i];  // corefinement changes its operands
        bool united_ok = false;
        try {
          united_ok = PMP::corefine_and_compute_union(a, b, united);
        } catch (const CGAL::Failure_exception&) {
          // Degenerate contacts between shells fail corefinement's own checks (kept on in this
          // file, see models/CMakeLists.txt): the shells stay as they are, signed by winding.
        }
        if (!united_ok) {
          ++repair.failed_unions;
          continue;
        }
        current = std::move(united);
        done.erase(done.begin() + static_cast<std::ptrdiff_t>(i));
        ++repair.merged_shells;
        merged = true;
        break;
      }
    }
    done.push_back(std::move(current));
  }
  return done;
}

// Share of the area whose inner side (just behind the centroid, against the normal) has winding
// number >= kEnclosedWinding. The probe distance is a small share of the triangle's height, so
// it stays inside thin walls.
double enclosed_share(const Mesh& mesh) {
  const WindingNumberTree winding(mesh);
  double enclosed = 0.0, total = 0.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double twice_area = n.norm();
    if (!(twice_area > 0.0)) continue;
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const double depth = 1e-3 * twice_area / longest;
    const Eigen::Vector3d probe = (a + b + c) / 3.0 - depth * n / twice_area;
    total += twice_area;
    if (winding(probe) >= kEnclosedWinding) enclosed += twice_area;
  }
  return total > 0.0 ? enclosed / total : 0.0;
}

Mesh repair_mesh_unchecked(const Mesh& welded, MeshReport& report);

}  // namespace

Mesh repair_mesh(const Mesh& welded, MeshReport& report) {
  try {
    return repair_mesh_unchecked(welded, report);
  } catch (const CGAL::Failure_exception& e) {
    throw InputError("mesh " + report.source + ": repair failed, CGAL refused the surface (" +
                     e.expression() + ")");
  }
}

namespace {

Mesh repair_mesh_unchecked(const Mesh& welded, MeshReport& report) {
  const auto start = std::chrono::steady_clock::now();
  MeshRepairReport& repair = report.repair;
  repair = MeshRepairReport{};
  repair.open_edges_before = report.open_edges;
  repair.nonmanifold_edges_before = report.nonmanifold_edges;
  repair.misoriented_edges_before = report.misoriented_edges;
  report.sign = SignMethod::ray_parity;
  if (welded.triangles.empty()) return welded;
  if (report.closed() && welded.volume() > 0.0 && count_components(welded) == 1) {
    repair.components = repair.closed_components = 1;
    return welded;  // one closed outward shell: nothing to repair
  }

  // 1. Orient the soup consistently (duplicating vertices where the surface is non-manifold).
  std::vector<Kernel::Point_3> points;
  points.reserve(welded.vertices.size());
  for (const auto& v : welded.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<Triangle> triangles;
  triangles.reserve(welded.triangles.size());
  for (const auto& t : welded.triangles)
    triangles.push_back({std::size_t(t[0]), std::size_t(t[1]), std::size_t(t[2])});
  const std::vector<Triangle> original = triangles;
  const std::vector<Kernel::Point_3> original_points = points;
  PMP::orient_polygon_soup(points, triangles);
  std::vector<bool> flipped(triangles.size());
  for (std::size_t i = 0; i < triangles.size(); ++i)
    flipped[i] = normal_of(points, triangles[i]).dot(normal_of(original_points, original[i])) < 0;
  if (!PMP::is_polygon_soup_a_polygon_mesh(triangles))
    throw InputError("mesh " + report.source + ": cannot be oriented as a surface");
  SurfaceMesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, triangles, mesh);
  // Faces come in polygon order; the flag survives garbage collection, and the faces snapping
  // adds (splitting border edges) start unflipped.
  auto face_flipped =
      mesh.add_property_map<SurfaceMesh::Face_index, bool>("f:flipped", false).first;
  for (const auto f : mesh.faces()) face_flipped[f] = flipped[f.idx()];

  // 2. Close small gaps: exact stitching, then snapping of near-coincident borders.
  repair.stitched_edges = PMP::stitch_borders(mesh);
  repair.snap_tolerance = kSnapToleranceShare * welded.bounds().diagonal().norm();
  if (has_border(mesh))
    repair.snapped_vertices = snap_and_stitch(mesh, repair.snap_tolerance, repair.stitched_edges);
  const std::size_t faces_before = mesh.number_of_faces();
  PMP::remove_degenerate_faces(mesh);
  mesh.collect_garbage();
  repair.degenerate_triangles = faces_before - mesh.number_of_faces();
  const double diagonal = welded.bounds().diagonal().norm();
  if (has_border(mesh)) fill_small_holes(mesh, kFillHoleShare * diagonal, repair);

  // 3. Per component: closed ones bound their volume, open ones face their bounding-box centre.
  std::vector<Component> parts = split_components(mesh, report.source);
  repair.components = parts.size();
  std::vector<ExactMesh> shells;
  std::vector<const SurfaceMesh*> kept;  // open or self-intersecting components, as they are
  bool self_intersecting_shell = false;
  for (Component& part : parts) {
    // The signed volume, not PMP::is_outward_oriented: that one looks at the faces around the
    // extreme vertex only, and asserts (or, with assertions off, may guess) when their projections
    // are collinear, which a self-intersecting shell can make happen (fuzz regression
    // mesh_off/extreme_vertex_collinear_neighbours.off).
    if (part.closed) ++repair.closed_components;
    const bool reverse = signed_volume(part.mesh) < 0.0;
    if (reverse) PMP::reverse_face_orientations(part.mesh);
    for (std::size_t i = 0; i < part.flipped.size(); ++i)
      repair.reoriented_triangles += part.flipped[i] != reverse;
    if (part.closed) {
      if (!PMP::does_self_intersect(part.mesh)) {
        shells.push_back(to_exact(part.mesh));
        continue;
      }
      self_intersecting_shell = true;  // corefinement needs clean operands
    }
    kept.push_back(&part.mesh);
  }

  // 4. Overlapping closed shells become their union.
  if (shells.size() > 1) shells = unite_shells(std::move(shells), repair);

  // Nothing to change (several disjoint closed shells, an open but oriented surface): the input,
  // bit for bit, so its triangle order and hence its surface samples stay as they were.
  const bool sign_by_winding = repair.failed_unions > 0 || self_intersecting_shell;
  repair.changed = points.size() != welded.vertices.size() || repair.stitched_edges > 0 ||
                   repair.snapped_vertices > 0 || repair.degenerate_triangles > 0 ||
                   repair.reoriented_triangles > 0 || repair.merged_shells > 0 ||
                   repair.filled_holes > 0;
  if (!repair.changed) {
    if (sign_by_winding || !report.closed()) {
      report.sign = SignMethod::winding_number;
      repair.enclosed_share = enclosed_share(welded);
    }
    repair.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return welded;
  }

  Mesh out;
  for (const ExactMesh& s : shells) append(s, out);
  for (const SurfaceMesh* k : kept) append(*k, out);
  repair.changed = true;
  report.vertices = out.vertices.size();
  report.triangles = out.triangles.size();
  count_edge_defects(out, report);
  report.area = out.area();
  report.volume = out.volume();
  // Parity counts overlapping or self-intersecting shells as XOR; the winding number as a union.
  if (!report.closed() || sign_by_winding) {
    report.sign = SignMethod::winding_number;
    repair.enclosed_share = enclosed_share(out);
  }
  repair.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace

std::string repair_summary(const MeshReport& report) {
  const MeshRepairReport& r = report.repair;
  std::ostringstream s;
  s << r.components << " component" << (r.components == 1 ? "" : "s") << " (" << r.closed_components
    << " closed)";
  if (r.reoriented_triangles) s << ", " << r.reoriented_triangles << " triangles reoriented";
  if (r.snapped_vertices)
    s << ", " << r.snapped_vertices << " border vertices snapped (within " << r.snap_tolerance
      << ")";
  if (r.stitched_edges) s << ", " << r.stitched_edges << " border edges stitched";
  if (r.degenerate_triangles)
    s << ", " << r.degenerate_triangles << " degenerate triangles removed";
  if (r.filled_holes)
    s << ", " << r.filled_holes << " hole" << (r.filled_holes == 1 ? "" : "s") << " filled ("
      << r.hole_triangles << " triangles)";
  if (r.merged_shells) s << ", " << r.merged_shells << " overlapping shells merged";
  if (r.failed_unions) s << ", " << r.failed_unions << " shell unions failed";
  if (report.sign == SignMethod::winding_number)
    s << ", " << static_cast<int>(100.0 * r.enclosed_share + 0.5)
      << " % of the area encloses a volume";
  return s.str();
}

void require_inside(const MeshReport& report, const std::string& part) {
  if (report.repair.enclosed_share >= kMinEnclosedShare) return;
  std::ostringstream m;
  m << part << " " << report.source << " has no inside: after repair " << report.open_edges
    << " open and " << report.nonmanifold_edges << " non-manifold edges remain and "
    << 100.0 * report.repair.enclosed_share << " % of its area encloses a volume (at least "
    << 100.0 * kMinEnclosedShare << " % needed: winding number >= " << kEnclosedWinding
    << " behind the surface), so it is an open sheet or a set of open patches without an "
       "inside and every penetration depth is undefined; close the mesh first (cmg inspect "
       "lists the counts)";
  throw InputError(m.str());
}

}  // namespace cmg
