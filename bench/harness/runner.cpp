#include "bench/harness/runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include "models/atomic_file.h"
#include "models/error.h"
#include "models/sanitizer_build.h"

extern char** environ;

namespace cmg::bench {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Active {
  Run run;
  pid_t pid = -1;
  Clock::time_point start;
  Clock::time_point term_time;
  bool term_sent = false;
  fs::path dir;
  std::string started_at;
};

/// The child's environment: ours, with the thread count pinned and malloc arenas bounded (each
/// glibc arena reserves 64 MB of address space, which RLIMIT_AS counts).
std::vector<std::string> child_environment(int threads) {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string s(*e);
    if (s.starts_with("OMP_NUM_THREADS=") || s.starts_with("MALLOC_ARENA_MAX=")) continue;
    env.push_back(s);
  }
  if (threads > 0) env.push_back("OMP_NUM_THREADS=" + std::to_string(threads));
  env.push_back("MALLOC_ARENA_MAX=2");
  return env;
}

std::vector<char*> c_strings(std::vector<std::string>& v) {
  std::vector<char*> out;
  for (auto& s : v) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

pid_t launch(const Run& run, const BenchSpec& spec, const RunnerOptions& o, const fs::path& dir,
             const std::string& started_at) {
  std::error_code ec;
  fs::remove_all(dir, ec);  // a run interrupted earlier starts over
  fs::create_directories(dir);
  std::vector<std::string> argv = plan_command(run, spec, o.executable, dir);
  write_file_atomic(dir / "run.json", json{{"run_id", run.id},
                                           {"index", run.index},
                                           {"run_hash", run.hash},
                                           {"parameters", run_parameters(run, spec)},
                                           {"command", argv},
                                           {"started_at", started_at}}
                                              .dump(2) +
                                          "\n");
  std::vector<std::string> env = child_environment(spec.threads);
  std::vector<char*> cargv = c_strings(argv), cenv = c_strings(env);
  const int out =
      ::open((dir / "stdout.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int err =
      ::open((dir / "stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (out < 0 || err < 0 || in < 0) throw InputError("cannot create the logs in " + dir.string());
  const rlim_t bytes = static_cast<rlim_t>(spec.memory_limit_mb * 1024.0 * 1024.0);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // Child: only async-signal-safe calls from here on.
    ::setpgid(0, 0);
    struct rlimit rl {
      bytes, bytes
    };
    if (!kShadowMemorySanitizer) ::setrlimit(RLIMIT_AS, &rl);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::execve(cargv[0], cargv.data(), cenv.data());
    const char msg[] = "cmg bench: exec failed\n";
    [[maybe_unused]] auto w = ::write(2, msg, sizeof msg - 1);
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here, so the group exists before we might signal it
  ::close(out);
  ::close(err);
  ::close(in);
  return pid;
}

std::string hms(double s) {
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  return buf;
}

}  // namespace

void prepare_sweep_dir(const BenchSpec& resolved, const fs::path& out_dir) {
  const fs::path f = spec_file(out_dir);
  if (fs::exists(f)) {
    const std::string existing = spec_hash(load_spec(f));
    if (existing != spec_hash(resolved))
      throw InputError(out_dir.string() + " holds another sweep (spec hash " + existing +
                       ", this one " + spec_hash(resolved) +
                       "); choose another --out or delete the folder");
  }
  fs::create_directories(out_dir / "runs");
  write_file_atomic(f, to_json(resolved).dump(2) + "\n");
}

SweepSummary run_sweep(const BenchSpec& spec, const std::vector<Run>& runs,
                       const RunnerOptions& o) {
  SweepSummary sum;
  sum.selected = runs.size();
  std::vector<const Run*> pending;
  for (const auto& r : runs) {
    const auto done = read_result(o.out_dir / "runs" / r.id);
    if (done && done->run_hash == r.hash && done->outcome != "interrupted")
      ++sum.skipped;
    else
      pending.push_back(&r);
  }
  if (o.progress)
    std::fprintf(stderr,
                 "[bench] %zu runs in this shard, %zu already finished, %zu to run, %d at a time\n",
                 sum.selected, sum.skipped, pending.size(), o.jobs);
  if (kShadowMemorySanitizer && !pending.empty())
    std::fprintf(
        stderr,
        "[bench] warning: memory_limit_mb is not applied: this is a sanitizer build, whose "
        "shadow memory reserves terabytes of address space (docs/reliability.md)\n");
  const auto t0 = Clock::now();
  std::vector<Active> active;
  std::size_t next = 0;
  auto interrupted = [&] { return o.interrupt && o.interrupt->load(); };

  try {
    while ((next < pending.size() || !active.empty()) && !interrupted()) {
      while (static_cast<int>(active.size()) < o.jobs && next < pending.size() && !interrupted()) {
        Active a;
        a.run = *pending[next++];
        a.dir = o.out_dir / "runs" / a.run.id;
        a.started_at = now_iso();
        a.start = Clock::now();
        a.pid = launch(a.run, spec, o, a.dir, a.started_at);
        active.push_back(std::move(a));
      }
      int status = 0;
      struct rusage ru {};
      const pid_t pid = ::wait4(-1, &status, WNOHANG, &ru);
      if (pid > 0) {
        auto it = std::find_if(active.begin(), active.end(),
                               [&](const Active& a) { return a.pid == pid; });
        if (it == active.end()) continue;
        ::kill(-pid, SIGKILL);  // anything the run left behind in its group
        ProcessOutcome p;
        p.wall_s = seconds_since(it->start);
        p.timed_out = it->term_sent;
        p.max_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;
        p.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                  1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
        if (WIFEXITED(status)) p.exit_code = WEXITSTATUS(status);
        if (WIFSIGNALED(status)) p.signal = WTERMSIG(status);
        const RunResult r = make_result(it->run, p, it->dir, it->started_at);
        write_file_atomic(it->dir / "result.json", to_json(r).dump(2) + "\n");
        ++sum.executed;
        if (r.solved) ++sum.solved;
        active.erase(it);
        if (o.progress) {
          const double el = seconds_since(t0);
          const std::size_t left = pending.size() - sum.executed;
          std::fprintf(
              stderr,
              "[bench] %zu/%zu done (%zu resumed), %zu solved, %zu running, elapsed %s, "
              "ETA %s | %s: %s%s in %.1f s\n",
              sum.skipped + sum.executed, sum.selected, sum.skipped, sum.solved, active.size(),
              hms(el).c_str(),
              hms(el / static_cast<double>(sum.executed) * static_cast<double>(left)).c_str(),
              r.run_id.c_str(), r.outcome.c_str(), r.solved ? " (solved)" : "", p.wall_s);
        }
        continue;
      }
      if (pid < 0 && errno != ECHILD && errno != EINTR)
        throw std::runtime_error(std::string("wait4 failed: ") + std::strerror(errno));
      // Watchdog.
      for (auto& a : active) {
        const double el = seconds_since(a.start);
        if (!a.term_sent && el > a.run.time_limit_s + spec.grace_s) {
          ::kill(-a.pid, SIGTERM);
          a.term_sent = true;
          a.term_time = Clock::now();
        } else if (a.term_sent && seconds_since(a.term_time) > o.kill_after_s) {
          ::kill(-a.pid, SIGKILL);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  } catch (...) {
    // The harness itself failed (e.g. a full disk): leave no run behind.
    for (auto& a : active) {
      ::kill(-a.pid, SIGKILL);
      ::waitpid(a.pid, nullptr, 0);
    }
    throw;
  }

  if (interrupted()) {
    sum.interrupted = true;
    // Stop the running children; they get no result.json, so a resumed sweep redoes them.
    for (auto& a : active) ::kill(-a.pid, SIGTERM);
    const auto t_term = Clock::now();
    while (!active.empty()) {
      int status = 0;
      const pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid > 0) {
        ::kill(-pid, SIGKILL);
        std::erase_if(active, [&](const Active& a) { return a.pid == pid; });
        continue;
      }
      if (pid < 0 && errno == ECHILD) break;
      if (seconds_since(t_term) > o.kill_after_s)
        for (auto& a : active) ::kill(-a.pid, SIGKILL);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (o.progress)
      std::fprintf(
          stderr,
          "[bench] interrupted: %zu runs finished now, unfinished ones will be redone on resume\n",
          sum.executed);
  }
  return sum;
}

}  // namespace cmg::bench
