#pragma once
// The command line's option tables (app/plan_options.h, app/options.h) as Python keyword
// arguments: names, types and defaults for the docstrings and the stub, and keyword arguments
// turned back into the command line they stand for, parsed by the same table.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "python/bindings.h"

namespace cmg::python {

/// One option as Python sees it.
struct PyOption {
  std::string flag;          ///< "--time-limit"
  std::string keyword;       ///< "time_limit"
  std::string type;          ///< Python annotation: bool, int, float, str
  std::string default_text;  ///< as --help shows it
  std::string description;
  std::string group;
  bool is_flag = false;  ///< takes no value on the command line
};

/// The options of `app` except `excluded` ones ("--out") and the positional ones.
std::vector<PyOption> option_table(const CLI::App& app, const std::vector<std::string>& excluded);

/// A default as a Python literal ("True", "\"cmg\"", "600").
std::string python_default(const PyOption& option);

/// "  keyword: type = default\n      description\n" per option, under "[group]" headings.
std::string option_doc(const std::vector<PyOption>& table);
/// "    keyword: type = default,  # description\n" per option (the stub's parameters).
std::string option_stub(const std::vector<PyOption>& table, const std::string& indent = "    ");

/// Parses `kwargs` with `app` as if given after `leading` on its command line ({"plan", file}):
/// TypeError naming `function` for an unknown keyword, InputError with CLI11's message for a
/// value the table refuses. Returns the names of the options given (app::given_options).
std::vector<std::string> parse_keywords(CLI::App& app, const std::vector<PyOption>& table,
                                        std::vector<std::string> leading, const py::kwargs& kwargs,
                                        const std::string& function);

/// The set-up options (SDF, samples, oracle; app/options.h) that Problem.load takes.
const std::vector<PyOption>& setup_options();
/// Parses them into `options`.
void parse_setup_keywords(const py::kwargs& kwargs, SetupOptions& options);

}  // namespace cmg::python
