#pragma once
#include <CLI/CLI.hpp>
#include <functional>

namespace cmg::app {

/// Each subcommand registers itself and returns the function that runs it (returns exit code).
using Runner = std::function<int()>;
Runner register_inspect(CLI::App& root);
Runner register_plan(CLI::App& root);
Runner register_replay(CLI::App& root);  // sim/ (MuJoCo + FCL), when built
Runner register_render(CLI::App& root);  // render/ (OSMesa), when built
Runner register_view(CLI::App& root);    // HTML viewer (three.js inlined)
Runner register_bench(CLI::App& root);   // bench/harness (sweeps and their reports)

}  // namespace cmg::app
