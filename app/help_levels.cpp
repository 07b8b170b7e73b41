#include "app/help_levels.h"

#include <algorithm>
#include <memory>
#include <stdexcept>

namespace cmg::app {
namespace {

class EverydayHelp : public CLI::Formatter {
 public:
  explicit EverydayHelp(std::vector<std::string> everyday) : everyday_(std::move(everyday)) {}

  // --help: as CLI11's, but only the everyday options (in the table's order, the help flags
  // last) and a closing line naming --help-all. (CLI11 2.1's make_groups is not virtual.)
  std::string make_help(const CLI::App* app, std::string name,
                        CLI::AppFormatMode mode) const override {
    if (mode != CLI::AppFormatMode::Normal) return CLI::Formatter::make_help(app, name, mode);
    std::vector<const CLI::Option*> shown = app->get_options(
        [this](const CLI::Option* opt) { return opt->nonpositional() && is_everyday(opt); });
    for (const CLI::Option* help : {app->get_help_ptr(), app->get_help_all_ptr()})
      if (help != nullptr) shown.push_back(help);
    const auto all = app->get_options([app](const CLI::Option* opt) {
      return opt->nonpositional() && opt != app->get_help_ptr() && opt != app->get_help_all_ptr();
    });
    // The subcommand's own name: `name` starts with argv[0], which may be a long path.
    return make_description(app) + make_usage(app, name) + make_positionals(app) +
           make_group("Everyday options", false, shown) + make_subcommands(app, mode) + "\n" +
           make_footer(app) + "`cmg " + app->get_name() + " --help-all` lists all " +
           std::to_string(all.size()) + " options, grouped, with their defaults.\n";
  }

 private:
  bool is_everyday(const CLI::Option* opt) const {
    return std::find(everyday_.begin(), everyday_.end(), opt->get_name()) != everyday_.end();
  }
  std::vector<std::string> everyday_;
};

}  // namespace

void add_help_levels(CLI::App& app, const std::vector<std::string>& everyday) {
  for (const std::string& name : everyday) {
    const auto found =
        app.get_options([&name](const CLI::Option* opt) { return opt->get_name() == name; });
    if (found.empty())
      throw std::logic_error(app.get_name() + ": everyday option " + name + " is not in its table");
  }
  app.set_help_flag("-h,--help", "the everyday options and their defaults");
  app.set_help_all_flag("--help-all", "every option, grouped, with its default");
  app.formatter(std::make_shared<EverydayHelp>(everyday));
}

}  // namespace cmg::app
