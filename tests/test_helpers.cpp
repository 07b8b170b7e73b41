#include "tests/test_helpers.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "planner/geometry/sdf_grid.h"

namespace cmg::test {

Mesh merged_mesh(const Mesh& a, const Mesh& b) {
  Mesh m = a;
  const int offset = static_cast<int>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const auto& t : b.triangles) m.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  return m;
}

Mesh box_mesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Mesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(),
                            k & 4 ? hi.z() : lo.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

Mesh sphere_mesh(const Eigen::Vector3d& c, double r, int slices, int stacks) {
  Mesh m;
  m.vertices.push_back(c + Eigen::Vector3d(0, 0, r));
  for (int i = 1; i < stacks; ++i) {
    const double th = M_PI * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double ph = 2 * M_PI * j / slices;
      m.vertices.push_back(c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph),
                                                   std::sin(th) * std::sin(ph), std::cos(th)));
    }
  }
  m.vertices.push_back(c + Eigen::Vector3d(0, 0, -r));
  const int bottom = static_cast<int>(m.vertices.size()) - 1;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * slices + (j % slices); };
  for (int j = 0; j < slices; ++j) m.triangles.emplace_back(0, ring(1, j), ring(1, j + 1));
  for (int i = 1; i < stacks - 1; ++i)
    for (int j = 0; j < slices; ++j) {
      m.triangles.emplace_back(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      m.triangles.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  for (int j = 0; j < slices; ++j)
    m.triangles.emplace_back(bottom, ring(stacks - 1, j + 1), ring(stacks - 1, j));
  return m;
}

Mesh torus_mesh(double R, double r, int major, int minor) {
  Mesh m;
  for (int i = 0; i < major; ++i) {
    const double u = 2 * M_PI * i / major;
    for (int j = 0; j < minor; ++j) {
      const double v = 2 * M_PI * j / minor;
      m.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u),
                              (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  }
  auto id = [&](int i, int j) { return (i % major) * minor + (j % minor); };
  for (int i = 0; i < major; ++i)
    for (int j = 0; j < minor; ++j) {
      m.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

CmgRun run_cmg(const std::string& args, const std::filesystem::path& dir) {
  const std::string cmd = std::string(CMG_EXE) + " " + args + " >" + (dir / "cmg.stdout").string() +
                          " 2>" + (dir / "cmg.stderr").string();
  const int status = std::system(cmd.c_str());
  auto slurp = [](const std::filesystem::path& f) {
    std::ifstream in(f);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir / "cmg.stdout"),
          slurp(dir / "cmg.stderr")};
}

OmplAppFiles write_omplapp_problem(const std::string& name, const std::string& extra) {
  const auto dir = scratch_dir("omplapp_" + name);
  const Mesh box = box_mesh({1, 1, 1}, {2, 1.5, 1.25});
  Mesh tetra;
  tetra.vertices = {{3, 1, 1}, {3.6, 1, 1}, {3, 1.4, 1}, {3, 1, 1.5}};
  tetra.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  write_obj(merged_mesh(box, tetra), dir / "robot.obj");
  write_obj(box_mesh({-10, 6, -10}, {10, 7, 10}), dir / "world.obj");
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& v : box.vertices) sum += 3 * v;
  for (const auto& v : tetra.vertices) sum += 3 * v;
  OmplAppFiles g{dir / (name + ".cfg"), sum / 36};
  std::ofstream(g.cfg) << "[problem]\nrobot = robot.obj\nworld = world.obj\n"
                       << "start.x = 0\nstart.y = 0\nstart.z = 0\nstart.theta = 0.7\n"
                       << "start.axis.x = 0\nstart.axis.y = 1\nstart.axis.z = 3\n"
                       << "goal.x = 1.5\ngoal.y = -1\ngoal.z = 0.5\ngoal.theta = -0.4\n"
                       << "goal.axis.x = 1\ngoal.axis.y = 0\ngoal.axis.z = 0\n"
                       << "volume.min.x = -3\nvolume.min.y = -4\nvolume.min.z = -3\n"
                       << "volume.max.x = 4\nvolume.max.y = 3\nvolume.max.z = 3\n"
                       << extra;
  return g;
}

std::filesystem::path scratch_dir(const std::string& name) {
  const auto dir = std::filesystem::path(CMG_BINARY_DIR) / "test-scratch" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::filesystem::path shared_cache_dir(const std::string& name) {
  const auto dir = std::filesystem::path(CMG_BINARY_DIR) / "test-scratch" / name;
  std::filesystem::create_directories(dir);
  return dir;
}

double brute_signed_distance(const Mesh& mesh, const Eigen::Vector3d& p) {
  const double d = brute_force_distance(mesh, p);
  return winding_number(mesh, p) > 0.5 ? -d : d;
}

CmgProcess::CmgProcess(const std::filesystem::path& log, const std::vector<std::string>& args)
    : log_(log) {
  std::vector<std::string> argv_storage{CMG_EXE};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_ = ::fork();
  if (pid_ == 0) {
    const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execv(CMG_EXE, argv.data());
    ::_exit(127);
  }
}

CmgProcess::~CmgProcess() {
  if (pid_ <= 0 || exited_) return;
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, nullptr, 0);
}

bool CmgProcess::reap(int options) {
  if (!exited_ && ::waitpid(pid_, &status_, options) == pid_) exited_ = true;
  return exited_;
}

std::string CmgProcess::log() const {
  std::ifstream in(log_, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

bool CmgProcess::wait_for(const std::string& text, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (log().find(text) == std::string::npos) {
    // A child that has ended will not write it (checked after it ends, for its last lines).
    if (reap(WNOHANG)) return log().find(text) != std::string::npos;
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

int CmgProcess::interrupt() {
  if (pid_ <= 0) return -1;
  if (!exited_) ::kill(pid_, SIGINT);
  reap(0);
  return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
}

}  // namespace cmg::test
