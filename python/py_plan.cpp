// cmg.plan and cmg.PlanResult: the plan pipeline (planner/pipeline/plan_pipeline.h) with the
// command line's option table (app/plan_options.h) as keyword arguments.
#include <pybind11/stl.h>

#include <sstream>
#include <vector>

#include "app/plan_options.h"
#include "models/error.h"
#include "python/bindings.h"
#include "python/option_table.h"
#ifdef CMG_RENDER
#include "render/tree_picture.h"
#endif

namespace cmg::python {
namespace {

// `cmg plan`'s options in Python: the output folder is save()'s argument, and replay and
// rendering are cmg.replay and cmg.render_strip.
const std::vector<PyOption>& options() {
  static const std::vector<PyOption> table = [] {
    CLI::App app;
    PlanOptions o;
    app::add_plan_options(app, o);
    return option_table(app, {"--out", "--verify", "--render"});
  }();
  return table;
}

std::string plan_doc() {
  std::ostringstream d;
  d << "Runs `cmg plan`'s pipeline on `problem` (a cmg.Problem): the search, post-processing,\n"
       "exact repair and checks, retries, strict certification and the report. The same\n"
       "options and seed give the same path bytes as the command line (PlanResult.save writes\n"
       "exactly what `cmg plan --out DIR` writes). Options are `cmg plan`'s, keyword style\n"
       "(--time-limit -> time_limit); ValueError with the command line's message for a bad\n"
       "value, TypeError for an unknown name. Ctrl-C stops the run and raises\n"
       "KeyboardInterrupt. `--out`, `--verify` and `--render` are save(), cmg.replay() and\n"
       "cmg.render_strip().\n\nOptions (default):\n";
  d << option_doc(options());
  return d.str();
}

PlanOptions parse_options(const PyProblem& problem, const py::kwargs& kwargs) {
  CLI::App app;
  PlanOptions o;
  app::add_plan_options(app, o);
  o.given = parse_keywords(app, options(), {"plan", problem.file}, kwargs, "plan");
  return o;
}

std::string stub() {
  std::ostringstream s;
  s << "# The cmg module's types; written at build time from `cmg plan`'s option table.\n"
       "from os import PathLike\n"
       "from typing import Any, Dict, Optional, Tuple, Union\n\n"
       "import numpy as np\n"
       "import numpy.typing as npt\n\n"
       "__version__: str\n\n"
       "class Problem:\n"
       "    @staticmethod\n"
       "    def load(\n        path: Union[str, PathLike],\n        *,\n"
    << option_stub(setup_options(), "        ")
    << "    ) -> Problem: ...\n"
       "    @property\n    def file(self) -> str: ...\n"
       "    @property\n    def name(self) -> str: ...\n"
       "    @property\n    def units(self) -> str: ...\n"
       "    @property\n"
       "    def static_mesh(self) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]]: ...\n"
       "    @property\n"
       "    def moving_mesh(self) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]]: ...\n"
       "    @property\n    def start(self) -> npt.NDArray[np.float64]: ...\n"
       "    @property\n    def goal(self) -> npt.NDArray[np.float64]: ...\n"
       "    @property\n    def normalization(self) -> Dict[str, Any]: ...\n"
       "    def clearance(self, poses: npt.ArrayLike, threads: int = 0) -> "
       "npt.NDArray[np.float64]: ...\n"
       "    def contacts(self, pose: npt.ArrayLike) -> Dict[str, npt.NDArray[Any]]: ...\n\n"
       "class PlanResult:\n"
       "    @property\n    def solved(self) -> bool: ...\n"
       "    @property\n    def status(self) -> str: ...\n"
       "    @property\n    def message(self) -> str: ...\n"
       "    @property\n    def interrupted(self) -> bool: ...\n"
       "    @property\n    def path(self) -> npt.NDArray[np.float64]: ...\n"
       "    @property\n    def report(self) -> Dict[str, Any]: ...\n"
       "    def save(self, dir: Union[str, PathLike]) -> str: ...\n\n"
       "def plan(\n    problem: Problem,\n    *,\n";
  s << option_stub(options());
  s << ") -> PlanResult: ...\n\n"
       "def replay(result_or_path_file: Union[PlanResult, str, PathLike], dynamic: bool = False,\n"
       "           threads: int = 0) -> Dict[str, Any]: ...\n"
       "def render_strip(result_or_path_file: Union[PlanResult, str, PathLike], width: int = 640,\n"
       "                 height: int = 480, panels: int = 6, columns: int = 0) -> "
       "npt.NDArray[np.uint8]: ...\n"
       "def render_frames(result_or_path_file: Union[PlanResult, str, PathLike], count: int = 8,\n"
       "                  width: int = 320, height: int = 240) -> npt.NDArray[np.uint8]: ...\n";
  return s.str();
}

py::array_t<double> path_array(const PlanRun& run) {
  const auto& poses = run.best.path.poses;
  py::array_t<double> a({static_cast<py::ssize_t>(poses.size()), py::ssize_t{7}});
  const PathFrame& frame = run.prepared->problem.path_frame;
  double* rows = a.mutable_data();
  for (std::size_t i = 0; i < poses.size(); ++i)
    write_pose_row(frame.to_file(poses[i]), rows + 7 * i);
  return a;
}

std::string save(PyPlanResult& self, const py::object& dir_arg) {
  const std::filesystem::path dir =
      py::str(py::module_::import("os").attr("fspath")(dir_arg)).cast<std::string>();
  PlanRun& run = *self.run;
  write_plan_files(run, dir);
#ifdef CMG_RENDER
  if (run.report.contains("tree_file")) {
    const auto picture = dir / (run.stem + ".tree.png");
    write_tree_picture(run.prepared->problem, run.prepared->normalized.normalization,
                       run.search.tree, picture);
    run.report["tree_picture"] = std::filesystem::absolute(picture).string();
  }
#endif
  write_plan_report(run, dir);
  return plan_path_file(run, dir).string();
}

}  // namespace

void bind_plan(py::module_& m) {
  py::class_<PyPlanResult>(m, "PlanResult", "One run of the plan pipeline (cmg.plan).")
      .def_property_readonly(
          "solved", [](const PyPlanResult& r) { return r.run->solved; },
          "A path that passed every check (the report's 'solved').")
      .def_property_readonly("status",
                             [](const PyPlanResult& r) { return to_string(r.run->search.status); })
      .def_property_readonly("message", [](const PyPlanResult& r) { return r.run->search.message; })
      .def_property_readonly("interrupted",
                             [](const PyPlanResult& r) { return r.run->interrupted; })
      .def_property_readonly(
          "path", [](const PyPlanResult& r) { return path_array(*r.run); },
          "(N, 7) float64: the kept path's poses as its .path file holds them, x y z qx qy qz\n"
          "qw (path frame, input units); (0, 7) when no search found one.")
      .def_property_readonly(
          "report", [](const PyPlanResult& r) { return to_python(r.run->report); },
          "The report (the .path.json sidecar) as a dict; 'path_file' and 'tree_file' are set\n"
          "by save().")
      .def("save", &save, py::arg("dir"),
           "Writes what `cmg plan --out DIR` writes into `dir`: config.json, <name>.path (when\n"
           "there is a path), <name>.path.json and, with tree=True, <name>.tree (and its\n"
           "picture). Returns the .path file's name.");
  static const std::string doc = plan_doc();
  m.def(
      "plan",
      [](const std::shared_ptr<PyProblem>& problem, const py::kwargs& kwargs) {
        const PlanOptions o = parse_options(*problem, kwargs);
        std::shared_ptr<const Problem> loaded = problem->problem;
        const double load_s = problem->load_seconds;
        auto run = run_interruptible([&](const std::atomic<bool>* stop) {
          StderrPlanSink sink(o.quiet);
          auto r = std::make_shared<PlanRun>(plan(*loaded, o, &sink, stop));
          sink.finish_line();
          return r;
        });
        run->report["times"]["load_s"] = load_s;
        run->report["times"]["total_s"] = run->report["times"]["total_s"].get<double>() + load_s;
        return PyPlanResult{run};
      },
      py::arg("problem"), doc.c_str());
  m.def("_stub", &stub, "The module's type stub (cmg.pyi), from the option table.");
  m.def(
      "_options",
      [] {
        py::list l;
        for (const PyOption& p : options()) {
          py::dict d;
          d["keyword"] = p.keyword;
          d["flag"] = p.flag;
          d["type"] = p.type;
          d["default"] = p.default_text;
          d["group"] = p.group;
          d["description"] = p.description;
          l.append(d);
        }
        return l;
      },
      "The option table plan() reads: one dict per option.");
}

}  // namespace cmg::python
