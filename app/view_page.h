#pragma once
// The self-contained HTML page of `cmg view`: the page code (viewer/*.html, *.js, *.css) and
// three.js (viewer/build/three.bundle.js, made by scripts/install-deps.sh) read at run time
// and inlined with the data, so the file opens from disk with no network and no server.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace cmg::app {

/// The viewer folder: $CMG_VIEWER_DIR, else <executable's folder>/../viewer, else the source
/// tree's viewer/ (compiled in). InputError naming the places looked in, and how to install
/// three.js, when none holds the page code and the three.js bundle.
std::filesystem::path find_viewer_dir();

/// The page: viewer.html with its CSS, three.js, the page script and `data` inlined (every
/// "</" in them escaped so that no inlined text ends its <script> element).
std::string viewer_page(const std::filesystem::path& viewer_dir, const nlohmann::json& data,
                        const std::string& title);

}  // namespace cmg::app
