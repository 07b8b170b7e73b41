#pragma once
// Shared pieces of the Python module (python/*.cpp): the Problem and plan-result holders, the
// Ctrl-C aware runner and the conversions between JSON and Python objects.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>

#include "models/problem.h"
#include "planner/geometry/problem_setup.h"
#include "planner/pipeline/plan_options.h"
#include "planner/pipeline/plan_pipeline.h"

namespace cmg::python {

namespace py = pybind11;

/// Raised as FileNotFoundError.
class MissingFile : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A loaded problem; the grids and samples (default set-up) are built on first use.
struct PyProblem {
  std::shared_ptr<const Problem> problem;
  std::string file;  ///< as given to load()
  double load_seconds = 0.0;
  SetupOptions setup;  ///< load()'s set-up options
  /// The set-up's grids, built by the first clearance() / contacts() call (GIL held; Ctrl-C
  /// raises KeyboardInterrupt and keeps nothing).
  const PreparedProblem& prepared();

 private:
  std::shared_ptr<PreparedProblem> prepared_;
  std::mutex mutex_;
};

/// One run of the plan pipeline.
struct PyPlanResult {
  std::shared_ptr<PlanRun> run;
};

/// The path argument's file name; MissingFile when it does not exist.
std::filesystem::path existing_file(const py::object& path, const char* what);

/// A pose as the path files write it, x y z qx qy qz qw, into row[0..6].
void write_pose_row(const Pose& file_pose, double* row);

/// JSON <-> Python objects (through the json module: the same numbers and key order).
py::object to_python(const nlohmann::json& value);

/// Runs `work(stop)` on a worker thread with the GIL released, checking for signals (Ctrl-C)
/// from the calling thread every 50 ms. On a signal the stop flag is set, the worker is waited
/// for (it stops within a poll of its loop) and the signal's exception (KeyboardInterrupt) is
/// raised. Exceptions of `work` are raised in the caller.
template <class Work>
auto run_interruptible(Work&& work)
    -> decltype(work(static_cast<const std::atomic<bool>*>(nullptr))) {
  using Result = decltype(work(static_cast<const std::atomic<bool>*>(nullptr)));
  std::atomic<bool> stop{false};
  std::packaged_task<Result()> task([&] { return work(&stop); });
  std::future<Result> done = task.get_future();
  bool signalled = false;
  {
    py::gil_scoped_release release;
    std::thread worker(std::move(task));
    while (done.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {  // the error stays set on this thread until raised below
        signalled = true;
        stop = true;
        break;
      }
    }
    worker.join();
  }
  if (signalled) {
    try {
      done.get();  // the work's own exception loses to the signal's
    } catch (...) {
    }
    throw py::error_already_set();
  }
  return done.get();
}

void bind_problem(py::module_& m);
void bind_plan(py::module_& m);
void bind_show(py::module_& m);  ///< replay and rendering

}  // namespace cmg::python
