#pragma once
// Small meshes and utilities shared by the tests.
#include <sys/types.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <initializer_list>
#include <random>
#include <string>
#include <vector>

#include "models/error.h"
#include "models/mesh.h"

namespace cmg::test {

/// Axis-aligned box [lo, hi], 12 outward triangles.
Mesh box_mesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
/// UV sphere of radius r about c.
Mesh sphere_mesh(const Eigen::Vector3d& c, double r, int slices = 24, int stacks = 12);
/// One mesh holding both meshes' triangles (b's indices shifted), e.g. two walls of a slot.
Mesh merged_mesh(const Mesh& a, const Mesh& b);
/// Torus about the z axis: major radius R, minor radius r.
Mesh torus_mesh(double R, double r, int major = 32, int minor = 16);

/// A generated OMPL.app problem: `<name>.cfg` with robot.obj (a box and a tetrahedron apart, so
/// that its vertex mean, solid centroid and mesh origin differ) and world.obj (a wall far from
/// the robot's free motion from start to goal, both inside the cfg's volume).
struct OmplAppFiles {
  std::filesystem::path cfg;
  /// The robot's vertex mean as OMPL.app computes it, by hand: assimp gives every corner of the
  /// OBJ box and of the tetrahedron three vertices (one per face normal), so it is
  /// (3 x 8 box corners + 3 x 4 tetrahedron corners) / 36.
  Eigen::Vector3d vertex_mean;
};
/// Writes one into scratch_dir("omplapp_" + name); `extra` is appended to the cfg text.
OmplAppFiles write_omplapp_problem(const std::string& name, const std::string& extra = "");

/// What a `cmg` run printed and its exit code (-1 if it did not exit normally).
struct CmgRun {
  int code = -1;
  std::string out, err;
};
/// Runs the built `cmg` with `args` (shell words), its stdout and stderr kept in files in `dir`.
CmgRun run_cmg(const std::string& args, const std::filesystem::path& dir);

/// A fresh empty folder under the build tree for one test.
std::filesystem::path scratch_dir(const std::string& name);
/// A cache folder shared by the test processes that ctest runs side by side: created, never
/// emptied. (A scratch_dir there was emptied by each process that started, under the others'
/// feet.) Safe to share: cache files are keyed by their content and written atomically.
std::filesystem::path shared_cache_dir(const std::string& name);

/// Signed distance by brute force: unsigned distance to every triangle, sign by winding number.
double brute_signed_distance(const Mesh& mesh, const Eigen::Vector3d& p);

/// A `cmg` child process (the built executable) with stdout and stderr in `log`, for the Ctrl-C
/// tests. The destructor kills it if it is still running.
class CmgProcess {
 public:
  CmgProcess(const std::filesystem::path& log, const std::vector<std::string>& args);
  ~CmgProcess();
  CmgProcess(const CmgProcess&) = delete;
  CmgProcess& operator=(const CmgProcess&) = delete;
  /// The log so far ("" until the child creates it).
  std::string log() const;
  /// Waits until the log holds `text` (not a fixed time: the machine may be loaded); false if
  /// it never does within `seconds`, or the child ends without writing it.
  bool wait_for(const std::string& text, double seconds = 120);
  /// Sends SIGINT (unless it has ended) and waits: the exit code, or -1 if it did not exit
  /// normally.
  int interrupt();

 private:
  bool reap(int options);  ///< waitpid with `options`; true once the child has ended
  std::filesystem::path log_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

// Expects `f()` to throw an InputError whose message contains every fragment.
template <typename F>
void expect_error(F f, std::initializer_list<std::string> fragments) {
  try {
    f();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    for (const auto& frag : fragments)
      EXPECT_NE(std::string(e.what()).find(frag), std::string::npos)
          << "message \"" << e.what() << "\" lacks \"" << frag << "\"";
  }
}

}  // namespace cmg::test
