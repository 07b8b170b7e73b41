// The `cmg` Python module (docs/python.md): exceptions and the parts in python/py_*.cpp.
#include <filesystem>

#include "models/error.h"
#include "models/stop_flag.h"
#include "python/bindings.h"

PYBIND11_MODULE(cmg, m) {
  namespace py = pybind11;
  m.doc() =
      "cmg: CMG-RRT planning of tight two-part assemblies, with verified paths.\n\n"
      "Problem.load reads a problem, plan() runs `cmg plan`'s pipeline, replay() proves a path\n"
      "in MuJoCo with the FCL cross-check, render_strip()/render_frames() draw it. Poses are\n"
      "x y z qx qy qz qw rows (the .path layout: quaternion w last), input units.";
  m.attr("__version__") = "0.1.0";
  // The command line's InputError is exit code 2 with a one-line message: here ValueError.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const cmg::python::MissingFile& e) {
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    } catch (const cmg::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const cmg::Interrupted& e) {  // a stop flag without a signal (run_interruptible)
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });
  cmg::python::bind_problem(m);
  cmg::python::bind_plan(m);
  cmg::python::bind_show(m);
}
