// cmg.Problem: loading, meshes and poses as NumPy arrays, clearance and contacts.
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>

#include "app/options.h"
#include "models/error.h"
#include "models/stop_flag.h"
#include "planner/geometry/pose_clearance.h"
#include "python/bindings.h"
#include "python/option_table.h"

namespace cmg::python {

std::filesystem::path existing_file(const py::object& path, const char* what) {
  const std::filesystem::path file =
      py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
  if (!std::filesystem::exists(file))
    throw MissingFile(std::string(what) + " not found: " + file.string());
  return file;
}

void write_pose_row(const Pose& f, double* row) {
  const Eigen::Quaterniond& q = f.orientation;
  const double values[7] = {f.position.x(), f.position.y(), f.position.z(), q.x(),
                            q.y(),          q.z(),          q.w()};
  std::copy(values, values + 7, row);
}

py::object to_python(const nlohmann::json& value) {
  return py::module_::import("json").attr("loads")(value.dump());
}

const PreparedProblem& PyProblem::prepared() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (prepared_) return *prepared_;
  }
  // Built on a worker so that Ctrl-C stops the grid builds; an interrupted set-up is not kept.
  return *run_interruptible([this](const std::atomic<bool>* stop) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!prepared_) {
      auto p = std::make_shared<PreparedProblem>(prepare_problem(*problem, resolve(setup), stop));
      if (p->interrupted) throw Interrupted("interrupted while building the SDF grids");
      prepared_ = std::move(p);
    }
    return static_cast<const PreparedProblem*>(prepared_.get());
  });
}

namespace {

// Vertices (V, 3) float64 and triangles (F, 3) int32.
py::tuple mesh_arrays(const Mesh& mesh, const Eigen::Vector3d& shift) {
  py::array_t<double> v({static_cast<py::ssize_t>(mesh.vertices.size()), py::ssize_t{3}});
  py::array_t<std::int32_t> f({static_cast<py::ssize_t>(mesh.triangles.size()), py::ssize_t{3}});
  auto vm = v.mutable_unchecked<2>();
  auto fm = f.mutable_unchecked<2>();
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) vm(i, k) = mesh.vertices[i][k] + shift[k];
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) fm(i, k) = mesh.triangles[i][k];
  return py::make_tuple(v, f);
}

// A pose as the path files write it: x y z qx qy qz qw.
py::array_t<double> pose_array(const Pose& file_pose) {
  py::array_t<double> a(7);
  write_pose_row(file_pose, a.mutable_data());
  return a;
}

using PoseRows = py::array_t<double, py::array::c_style | py::array::forcecast>;

PoseRows pose_rows(const py::object& poses, bool single) {
  PoseRows a = PoseRows::ensure(poses);
  if (!a) throw InputError("poses must be an array of numbers");
  const bool ok = single ? (a.ndim() == 1 && a.shape(0) == 7) : (a.ndim() == 2 && a.shape(1) == 7);
  if (!ok)
    throw InputError(
        std::string(single ? "pose must have shape (7,)" : "poses must have shape (N, 7)") +
        ": x y z qx qy qz qw");
  return a;
}

py::array_t<double> clearance(PyProblem& self, const py::object& poses, int threads) {
  const PoseRows rows = pose_rows(poses, false);
  const auto n = static_cast<std::size_t>(rows.shape(0));
  py::array_t<double> out(static_cast<py::ssize_t>(n));
  const double* in = rows.data();
  double* values = out.mutable_data();
  const PreparedProblem& p = self.prepared();
  {
    py::gil_scoped_release release;
    clearance_of_poses(p, in, n, values, threads);
  }
  return out;
}

py::dict contacts(PyProblem& self, const py::object& pose) {
  const PoseRows row = pose_rows(pose, true);
  const PreparedProblem& p = self.prepared();
  const Pose q = normalized_pose_of_row(p, row.data());
  std::vector<Contact> found;
  const Config c = pose_to_config(q);
  p.oracle->contacts(c, found);
  const double delta = p.oracle->config().delta;
  p.oracle->append_reverse_in_band(c, found, -delta, delta);
  const Normalization& norm = p.normalized.normalization;
  const auto n = static_cast<py::ssize_t>(found.size());
  py::array_t<double> points({n, py::ssize_t{3}}), normals({n, py::ssize_t{3}});
  py::array_t<double> depths(n);
  py::array_t<bool> reverse(n);
  auto pm = points.mutable_unchecked<2>();
  auto nm = normals.mutable_unchecked<2>();
  auto dm = depths.mutable_unchecked<1>();
  auto rm = reverse.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const Contact& k = found[static_cast<std::size_t>(i)];
    // Normalized world -> input world: p_world = p_n / scale + center.
    const Eigen::Vector3d world = k.point.cast<double>() / norm.scale + norm.center;
    const Eigen::Vector3d normal = k.normal.cast<double>().normalized();
    for (int a = 0; a < 3; ++a) {
      pm(i, a) = world[a];
      nm(i, a) = normal[a];
    }
    dm(i) = -static_cast<double>(k.distance) / norm.scale;
    rm(i) = k.reverse;
  }
  py::dict d;
  d["points"] = points;
  d["normals"] = normals;
  d["depths"] = depths;
  d["reverse"] = reverse;
  return d;
}

const std::string& load_doc() {
  static const std::string doc =
      "Loads an instance.json, a scene file (scenes/*.json) or an OMPL.app problem (.cfg):\n"
      "whatever `cmg plan` accepts. FileNotFoundError for a missing file, ValueError (the\n"
      "command line's one-line message) for bad content. The keyword arguments are `cmg\n"
      "plan`'s set-up options, for the grids that clearance() and contacts() query (plan()\n"
      "takes its own):\n" +
      option_doc(setup_options());
  return doc;
}

}  // namespace

void bind_problem(py::module_& m) {
  py::class_<PyProblem, std::shared_ptr<PyProblem>>(
      m, "Problem",
      "A two-part problem: a static part, a moving part, its start and goal poses.\n\n"
      "Poses are 7-vectors in the .path files' layout: x y z qx qy qz qw (position in input\n"
      "units, then the unit quaternion with w LAST), in the problem's path frame (the\n"
      "'pose_frame' of the .path.json sidecar: the moving mesh's own frame, or OMPL.app's robot\n"
      "frame for a .cfg problem).")
      .def_static(
          "load",
          [](const py::object& path, const py::kwargs& setup) {
            const auto file = existing_file(path, "problem file");
            auto self = std::make_shared<PyProblem>();
            parse_setup_keywords(setup, self->setup);
            const auto t0 = std::chrono::steady_clock::now();
            Problem problem = load_problem(file);
            app::check_closed_meshes(problem);
            self->load_seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            self->problem = std::make_shared<const Problem>(std::move(problem));
            self->file = file.string();
            return self;
          },
          py::arg("path"), load_doc().c_str())
      .def_property_readonly(
          "file", [](const PyProblem& s) { return s.file; }, "The problem file as given to load().")
      .def_property_readonly("name", [](const PyProblem& s) { return s.problem->name; })
      .def_property_readonly("units", [](const PyProblem& s) { return s.problem->units; })
      .def_property_readonly(
          "static_mesh",
          [](const PyProblem& s) {
            const Mesh world =
                s.problem->static_mesh.transformed(s.problem->static_pose.isometry());
            return mesh_arrays(world, Eigen::Vector3d::Zero());
          },
          "(V, F): vertices (V, 3) float64 in input units, world frame; triangles (F, 3) int32.")
      .def_property_readonly(
          "moving_mesh",
          [](const PyProblem& s) {
            return mesh_arrays(s.problem->moving_mesh, -s.problem->path_frame.offset);
          },
          "(V, F): the moving part in the path frame (a pose p = (x, y z, q) puts vertex v at\n"
          "R(q) v + x), input units; triangles (F, 3) int32.")
      .def_property_readonly(
          "start",
          [](const PyProblem& s) {
            return pose_array(s.problem->path_frame.to_file(s.problem->start));
          },
          "Start pose, x y z qx qy qz qw (path frame, input units).")
      .def_property_readonly(
          "goal",
          [](const PyProblem& s) {
            return pose_array(s.problem->path_frame.to_file(s.problem->goal));
          },
          "Goal pose, x y z qx qy qz qw (path frame, input units).")
      .def_property_readonly(
          "normalization",
          [](const PyProblem& s) {
            const Normalization n = normalize(*s.problem).normalization;
            py::dict d;
            d["scale"] = n.scale;
            d["center"] = py::make_tuple(n.center.x(), n.center.y(), n.center.z());
            d["moving_offset"] =
                py::make_tuple(n.moving_offset.x(), n.moving_offset.y(), n.moving_offset.z());
            return d;
          },
          "The similarity p_n = scale * (p - center) that puts the assembled pair in the unit\n"
          "sphere (the .path.json 'normalization'); moving_offset is the moving part's centroid.")
      .def("clearance", &clearance, py::arg("poses"), py::arg("threads") = 0,
           "F(q) for each row of an (N, 7) array of poses (x y z qx qy qz qw): the SDF grids'\n"
           "clearance in input units (negative: penetration), both directions, as `cmg plan`'s\n"
           "oracle reads it with the same set-up. Runs in parallel on `threads` OpenMP\n"
           "threads (0: all cores) with the GIL released. The grids (load()'s set-up) are built,\n"
           "or read from the SDF cache, on first use.")
      .def("contacts", &contacts, py::arg("pose"),
           "The oracle's contacts at one pose (7-vector): the surface samples within delta of\n"
           "the other part, as a dict of arrays: points (K, 3) world, input units; normals\n"
           "(K, 3) unit, the direction that clears the contact; depths (K,) input units,\n"
           "positive inside; reverse (K,) bool, True for a static sample in the moving part.");
}

}  // namespace cmg::python
