#include "app/view_page.h"

#include <unistd.h>

#include <cstdlib>
#include <vector>

#include "models/atomic_file.h"
#include "models/error.h"

namespace cmg::app {
namespace {

const char* const kPageFiles[] = {"viewer.html", "viewer.css", "viewer.js"};
// The part of three.js the page uses, bundled by scripts/install-deps.sh (viewer/three-imports.js).
const char* const kThreeBundle = "build/three.bundle.js";

bool complete(const std::filesystem::path& dir) {
  for (const char* f : kPageFiles)
    if (!std::filesystem::is_regular_file(dir / f)) return false;
  return std::filesystem::is_regular_file(dir / kThreeBundle);
}

std::filesystem::path executable_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

// Inlined text must not close its element: "</script" -> "<\/script" is the same JS string or
// regular expression, and "<\/" is a valid JSON escape of "</".
std::string escape_closing_tags(std::string text) {
  for (std::size_t at = 0; (at = text.find("</", at)) != std::string::npos; at += 3)
    text.replace(at, 2, "<\\/");
  return text;
}

// Replaces the first `marker` at or after `from` and moves `from` past the inserted text, so
// that inlined text is never searched for the next marker.
void replace_marker(std::string& page, std::size_t& from, const std::string& marker,
                    const std::string& text) {
  const auto at = page.find(marker, from);
  if (at == std::string::npos) throw InputError("viewer.html: no " + marker + " marker");
  page.replace(at, marker.size(), text);
  from = at + text.size();
}

std::string html_text(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

}  // namespace

std::filesystem::path find_viewer_dir() {
  std::vector<std::filesystem::path> places;
  if (const char* env = std::getenv("CMG_VIEWER_DIR"); env && *env) places.emplace_back(env);
  if (const auto exe = executable_dir(); !exe.empty()) places.push_back(exe / ".." / "viewer");
  places.emplace_back(CMG_SOURCE_VIEWER_DIR);
  std::string looked;
  for (const auto& p : places) {
    if (complete(p)) return p.lexically_normal();
    looked += (looked.empty() ? "" : ", ") + p.lexically_normal().string();
  }
  throw InputError(
      std::string("view: the viewer's page code or three.js is missing (looked for viewer.js "
                  "and ") +
      kThreeBundle + " in " + looked +
      "): run scripts/install-deps.sh (npm ci and the three.js bundle in viewer/) or set "
      "CMG_VIEWER_DIR");
}

std::string viewer_page(const std::filesystem::path& dir, const nlohmann::json& data,
                        const std::string& title) {
  std::string page = read_file(dir / "viewer.html");
  std::size_t from = 0;  // markers in document order
  replace_marker(page, from, "{{TITLE}}", html_text(title));
  replace_marker(page, from, "{{CSS}}", escape_closing_tags(read_file(dir / "viewer.css")));
  replace_marker(page, from, "{{DATA}}", escape_closing_tags(data.dump()));
  replace_marker(page, from, "{{THREE}}", escape_closing_tags(read_file(dir / kThreeBundle)));
  replace_marker(page, from, "{{SCRIPT}}", escape_closing_tags(read_file(dir / "viewer.js")));
  return page;
}

}  // namespace cmg::app
