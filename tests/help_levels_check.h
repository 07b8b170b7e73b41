#pragma once
// The two help levels of a subcommand (app/help_levels.h), checked against its option table:
// `cmg <command> --help` lists its everyday options (with their defaults) and names --help-all,
// `cmg <command> --help-all` lists every option of the table with its default.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_helpers.h"

namespace cmg::test {

/// The options a help text lists: a line "  --name ..." or "  -h,--name ..." (descriptions that
/// mention an option do not count).
inline std::set<std::string> listed_options(const std::string& help) {
  static const std::regex line(R"(^  (?:-[a-zA-Z],)?(--[a-z0-9-]+)\b.*)");
  std::set<std::string> names;
  std::istringstream in(help);
  for (std::string l; std::getline(in, l);)
    if (std::smatch m; std::regex_match(l, m, line)) names.insert(m[1]);
  return names;
}

/// The line of `help` that lists `name`, or "".
inline std::string option_line(const std::string& help, const std::string& name) {
  std::istringstream in(help);
  for (std::string l; std::getline(in, l);)
    if (listed_options(l + "\n").count(name)) return l;
  return "";
}

inline void expect_help_levels(const std::string& command, const CLI::App& table,
                               const std::vector<std::string>& everyday) {
  const auto dir = scratch_dir("help_levels_" + command);
  const CmgRun brief = run_cmg(command + " --help", dir);
  ASSERT_EQ(brief.code, 0) << brief.err;
  std::set<std::string> expected(everyday.begin(), everyday.end());
  expected.insert({"--help", "--help-all"});
  EXPECT_EQ(listed_options(brief.out), expected) << brief.out;
  std::size_t options = 0;  // the table's, without its own help flag
  for (const CLI::Option* opt : table.get_options())
    if (opt->nonpositional() && opt->get_name() != "--help") ++options;
  EXPECT_NE(brief.out.find("`cmg " + command + " --help-all` lists all " + std::to_string(options) +
                           " options"),
            std::string::npos)
      << brief.out;
  const CmgRun all = run_cmg(command + " --help-all", dir);
  ASSERT_EQ(all.code, 0) << all.err;
  const std::set<std::string> listed = listed_options(all.out);
  for (const CLI::Option* opt : table.get_options()) {
    if (!opt->nonpositional()) {
      // Positionals: in both, by name.
      EXPECT_NE(all.out.find("  " + opt->get_name()), std::string::npos) << opt->get_name();
      EXPECT_NE(brief.out.find("  " + opt->get_name()), std::string::npos) << opt->get_name();
      continue;
    }
    EXPECT_TRUE(listed.count(opt->get_name())) << opt->get_name() << " missing from --help-all";
    // Both levels show the default of every option they list.
    if (opt->get_default_str().empty()) continue;
    const std::string with_default = "=" + opt->get_default_str();
    EXPECT_NE(option_line(all.out, opt->get_name()).find(with_default), std::string::npos)
        << opt->get_name() << " default " << opt->get_default_str();
    if (std::count(everyday.begin(), everyday.end(), opt->get_name())) {
      EXPECT_NE(option_line(brief.out, opt->get_name()).find(with_default), std::string::npos)
          << opt->get_name() << " default " << opt->get_default_str();
    }
  }
  // Grouped as the table groups them.
  for (const CLI::Option* opt : table.get_options()) {
    if (opt->nonpositional() && opt->get_group() != "Options") {
      EXPECT_NE(all.out.find("\n" + opt->get_group() + ":\n"), std::string::npos)
          << opt->get_group();
    }
  }
}

}  // namespace cmg::test
