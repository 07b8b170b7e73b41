#include "python/option_table.h"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "app/options.h"
#include "models/error.h"

namespace cmg::python {

std::vector<PyOption> option_table(const CLI::App& app, const std::vector<std::string>& excluded) {
  std::vector<PyOption> table;
  for (const CLI::Option* opt : app.get_options()) {
    const std::string name = opt->get_name();
    if (!opt->nonpositional() || name.empty() || name == "--help" ||
        std::find(excluded.begin(), excluded.end(), name) != excluded.end())
      continue;
    PyOption p;
    p.flag = name;
    p.keyword = name.substr(2);
    std::replace(p.keyword.begin(), p.keyword.end(), '-', '_');
    p.is_flag = opt->get_items_expected_max() == 0;
    const std::string type = opt->get_type_name();
    auto starts = [&type](const char* prefix) { return type.rfind(prefix, 0) == 0; };
    p.type = p.is_flag || starts("BOOLEAN")    ? "bool"
             : starts("FLOAT")                 ? "float"
             : starts("INT") || starts("UINT") ? "int"
                                               : "str";
    p.default_text = p.is_flag ? "false" : opt->get_default_str();
    p.description = opt->get_description();
    p.group = opt->get_group();
    table.push_back(std::move(p));
  }
  return table;
}

std::string python_default(const PyOption& p) {
  if (p.type == "bool") {
    std::string v = p.default_text;
    for (char& c : v) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return v == "true" || v == "1" || v == "yes" || v == "on" ? "True" : "False";
  }
  if (p.type == "str") {
    std::string quoted = "\"";
    for (char c : p.default_text) quoted += c == '"' ? std::string("\\\"") : std::string(1, c);
    return quoted + "\"";
  }
  return p.default_text.empty() ? "None" : p.default_text;
}

std::string option_doc(const std::vector<PyOption>& table) {
  std::ostringstream d;
  std::string group;
  for (const PyOption& p : table) {
    if (p.group != group) d << "\n  [" << (group = p.group) << "]\n";
    d << "  " << p.keyword << ": " << p.type << " = " << python_default(p) << "\n      "
      << p.description << "\n";
  }
  return d.str();
}

std::string option_stub(const std::vector<PyOption>& table, const std::string& indent) {
  std::ostringstream s;
  for (const PyOption& p : table) {
    std::string doc = p.description;
    std::replace(doc.begin(), doc.end(), '\n', ' ');
    s << indent << p.keyword << ": " << p.type << " = " << python_default(p) << ",  # " << doc
      << "\n";
  }
  return s.str();
}

std::vector<std::string> parse_keywords(CLI::App& app, const std::vector<PyOption>& table,
                                        std::vector<std::string> args, const py::kwargs& kwargs,
                                        const std::string& function) {
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    const auto opt = std::find_if(table.begin(), table.end(),
                                  [&](const PyOption& p) { return p.keyword == name; });
    if (opt == table.end())
      throw py::type_error(function + "() got an unexpected keyword argument '" + name + "'");
    const bool is_bool =
        py::isinstance<py::bool_>(value) ||
        py::str(py::type::of(value).attr("__name__")).cast<std::string>() == "bool_";
    if (opt->is_flag) {
      if (!is_bool) throw InputError(opt->flag + " is a flag: pass True or False");
      if (value.cast<bool>()) args.push_back(opt->flag);
      continue;
    }
    args.push_back(opt->flag);
    if (is_bool)
      args.push_back(value.cast<bool>() ? "true" : "false");
    else if (py::isinstance<py::float_>(value))
      args.push_back(py::repr(value).cast<std::string>());  // shortest round-trip digits
    else
      args.push_back(py::str(value).cast<std::string>());
  }
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    throw InputError(e.what());
  }
  return app::given_options(app);
}

const std::vector<PyOption>& setup_options() {
  static const std::vector<PyOption> table = [] {
    CLI::App app;
    SetupOptions o;
    app::add_setup_options(app, o);
    return option_table(app, {});
  }();
  return table;
}

void parse_setup_keywords(const py::kwargs& kwargs, SetupOptions& o) {
  CLI::App app;
  app::add_setup_options(app, o);
  parse_keywords(app, setup_options(), {"load"}, kwargs, "load");
  resolve(o);  // the command line's checks of the values
}

}  // namespace cmg::python
