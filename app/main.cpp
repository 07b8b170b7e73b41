// cmg: plan, prove and show tight two-part assembly motions. One executable, subcommands.
#include <omp.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <map>
#include <new>

#include "app/commands.h"
#include "app/oom_report.h"
#include "app/options.h"
#include "models/error.h"

namespace {

/// The largest count in OMP_NUM_THREADS ("n" or a nested list "n,m,..."), 0 when unset or not a
/// number (OpenMP then ignores it too).
long largest_env_thread_count() {
  const char* env = std::getenv("OMP_NUM_THREADS");
  long largest = 0;
  for (const char* p = env; p && *p;) {
    char* end = nullptr;
    const long n = std::strtol(p, &end, 10);
    if (end == p) break;
    largest = std::max(largest, n);
    p = *end == ',' ? end + 1 : end;
    if (*end != ',') break;
  }
  return largest;
}

}  // namespace

int main(int argc, char** argv) {
  // Out of memory in any thread (most allocations run inside OpenMP regions, which cannot pass an
  // exception on, so std::terminate aborted with a core dump): say so and exit.
  std::set_new_handler([] {
    static const char message[] =
        "error: out of memory (lower --samples, --exact-samples, --point-samples or "
        "--sdf-resolution, or raise the memory limit)\n";
    [[maybe_unused]] const auto written = write(STDERR_FILENO, message, sizeof message - 1);
    cmg::app::write_oom_report();  // `cmg plan`: the report names the cause
    std::_Exit(cmg::app::kFailed);
  });
  CLI::App app{"cmg: CMG-RRT planning of tight two-part assemblies, with verified paths"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "cmg 0.1.0");
  // Inherited by every subcommand created after it (plan and replay also give --help a short form).
  app.set_help_all_flag("--help-all", "every option, with its default");
  std::map<CLI::App*, cmg::app::Runner> runners;
  auto add = [&](cmg::app::Runner (*reg)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    cmg::app::Runner r = reg(app);
    runners[app.get_subcommands({})[before]] = std::move(r);
  };
  add(&cmg::app::register_inspect);
  add(&cmg::app::register_plan);
#ifdef CMG_HAVE_SIM
  add(&cmg::app::register_replay);
#endif
#ifdef CMG_HAVE_RENDER
  add(&cmg::app::register_render);
#endif
  add(&cmg::app::register_view);
  add(&cmg::app::register_bench);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : cmg::app::kInputError;
  }
  // --threads 0 takes OpenMP's default, which OMP_NUM_THREADS sets: 100000000 crashed the plan
  // with SIGSEGV, as --threads 1e9 once did, so it gets the same bound. The variable is read
  // before any OpenMP call: LLVM's libomp (the sanitizer builds') sizes its thread tables from it
  // when it starts, and 100000000 asked for 64 GB there before the bound below was reached.
  if (const long n = largest_env_thread_count(); n > 1024) {
    std::cerr << "error: OMP_NUM_THREADS asks for " << n
              << " threads, more than 1024: unset it or lower it\n";
    return cmg::app::kInputError;
  }
  if (const int n = omp_get_max_threads(); n > 1024) {
    std::cerr << "error: OMP_NUM_THREADS asks for " << n
              << " threads, more than 1024: unset it or lower it\n";
    return cmg::app::kInputError;
  }
  try {
    for (auto* sub : app.get_subcommands()) return runners.at(sub)();
  } catch (const cmg::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return cmg::app::kInputError;
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return cmg::app::kFailed;
  }
  return cmg::app::kInputError;
}
