#include "sim/mjcf.h"

#include <algorithm>
#include <cstdio>
#include <numeric>

#include "sim/mujoco_scene.h"

namespace cmg::sim {
namespace {

// Spatial groups of pieces (median splits of the box centres), so that MuJoCo's body-level
// broadphase can skip groups far from the other part: in 2.2 every geom pair of two colliding
// bodies is tested, which is quadratic in the piece count otherwise.
void group(const std::vector<ConvexPiece>& pieces, std::vector<int> ids, int per_body,
           std::vector<std::vector<int>>& out) {
  if (static_cast<int>(ids.size()) <= per_body) {
    if (!ids.empty()) out.push_back(std::move(ids));
    return;
  }
  Eigen::AlignedBox3d box;
  for (int i : ids) box.extend(pieces[i].box.center());
  int axis;
  box.sizes().maxCoeff(&axis);
  const std::size_t mid = ids.size() / 2;
  std::nth_element(ids.begin(), ids.begin() + mid, ids.end(), [&](int a, int b) {
    return pieces[a].box.center()[axis] < pieces[b].box.center()[axis];
  });
  group(pieces, std::vector<int>(ids.begin(), ids.begin() + mid), per_body, out);
  group(pieces, std::vector<int>(ids.begin() + mid, ids.end()), per_body, out);
}

std::vector<std::vector<int>> groups(const std::vector<ConvexPiece>& pieces, int per_body) {
  std::vector<int> ids(pieces.size());
  std::iota(ids.begin(), ids.end(), 0);
  std::vector<std::vector<int>> out;
  group(pieces, std::move(ids), std::max(1, per_body), out);
  return out;
}

std::string fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

std::string vec(const Eigen::Vector3d& v) {
  char b[96];
  std::snprintf(b, sizeof b, "%.10g %.10g %.10g", v.x(), v.y(), v.z());
  return b;
}

std::string quat(const Eigen::Quaterniond& q) {
  char b[112];
  std::snprintf(b, sizeof b, "%.12g %.12g %.12g %.12g", q.w(), q.x(), q.y(), q.z());
  return b;
}

void add_meshes(std::string& xml, const std::vector<ConvexPiece>& pieces, const char* prefix) {
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    xml += "    <mesh name=\"" + std::string(prefix) + std::to_string(i) + "\" vertex=\"";
    for (std::size_t k = 0; k < pieces[i].vertices.size(); ++k) {
      if (k) xml += ' ';
      xml += vec(pieces[i].vertices[k]);
    }
    xml += "\"/>\n";
  }
}

// One body per spatial group of pieces; returns the number of bodies.
int add_bodies(std::string& xml, const std::vector<ConvexPiece>& pieces, int per_body,
               const char* prefix, const char* cls, const std::string& indent) {
  const auto gs = groups(pieces, per_body);
  for (std::size_t g = 0; g < gs.size(); ++g) {
    xml += indent + "<body name=\"" + cls + "_" + std::to_string(g) + "\">\n";
    for (int i : gs[g])
      xml += indent + "  <geom class=\"" + cls + "\" name=\"" + prefix + std::to_string(i) +
             "\" mesh=\"" + prefix + std::to_string(i) + "\"/>\n";
    xml += indent + "</body>\n";
  }
  return static_cast<int>(gs.size());
}

std::string size_element(int nconmax, int njmax) {
  return "<size nconmax=\"" + std::to_string(nconmax) + "\" njmax=\"" + std::to_string(njmax) +
         "\"/>";
}

}  // namespace

std::string resize_mjcf(const std::string& xml, int nconmax, int njmax) {
  // After the opening tag: the comment before it holds the problem's name.
  const std::size_t at = xml.find("<size nconmax=", xml.find("<mujoco "));
  const std::size_t end = at == std::string::npos ? at : xml.find("/>", at);
  if (end == std::string::npos) throw SimError("resize_mjcf: the model has no <size> element");
  return xml.substr(0, at) + size_element(nconmax, njmax) + xml.substr(end + 2);
}

MjcfScene make_mjcf(const std::vector<ConvexPiece>& static_pieces,
                    const std::vector<ConvexPiece>& moving_pieces, const Pose& start,
                    double moving_radius, const MjcfConfig& c, const std::string& comment) {
  MjcfScene s;
  s.static_geoms = static_cast<int>(static_pieces.size());
  s.moving_geoms = static_cast<int>(moving_pieces.size());
  // MuJoCo 2.2 makes one contact per geom pair; pairs within the margin are recorded even when
  // inactive, so size the contact buffer by the piece counts (the default 100 overflows). Only
  // active contacts (dist < 0) get constraint rows; njmax stays moderate because mjData's stack
  // grows with its square (njmax 4000 made a 600 MB mjData).
  s.nconmax =
      c.nconmax > 0 ? c.nconmax : std::clamp(4 * (s.static_geoms + s.moving_geoms), 500, 200000);
  s.njmax = c.njmax > 0 ? c.njmax : 1000;
  const double inertia = 0.4 * c.mass * moving_radius * moving_radius;

  std::string& x = s.xml;
  std::string safe = comment;  // "--" may not appear inside an XML comment
  for (std::size_t i; (i = safe.find("--")) != std::string::npos;) safe.replace(i, 2, "- -");
  x += "<!--\n" + safe + "\n-->\n";
  x += "<mujoco model=\"cmg_replay\">\n";
  x += "  <compiler inertiafromgeom=\"false\"/>\n";
  x += "  <option timestep=\"" + fmt("%.9g", c.timestep) + "\" gravity=\"0 0 " +
       fmt("%.9g", c.gravity == 0 ? 0.0 : -c.gravity) + "\"/>\n";
  x += "  " + size_element(s.nconmax, s.njmax) + "\n";
  // margin = gap: contacts within the margin are reported but exert force only when dist < 0.
  const std::string contact = "margin=\"" + fmt("%.9g", c.margin) + "\" gap=\"" +
                              fmt("%.9g", c.margin) + "\" condim=\"3\" friction=\"" +
                              fmt("%.9g", c.friction) + " 0.005 0.0001\" solref=\"" +
                              fmt("%.9g", c.contact_timeconst) + " 1\"";
  x += "  <default>\n";
  x += "    <default class=\"static\"><geom type=\"mesh\" " + contact +
       " rgba=\"0.62 0.64 0.70 1\"/></default>\n";
  x += "    <default class=\"moving\"><geom type=\"mesh\" " + contact +
       " rgba=\"0.90 0.45 0.15 1\"/></default>\n";
  x += "  </default>\n";
  x += "  <asset>\n";
  add_meshes(x, static_pieces, "s");
  add_meshes(x, moving_pieces, "m");
  x += "  </asset>\n";
  x += "  <worldbody>\n";
  x += "    <light pos=\"0 0 4\" dir=\"0 0 -1\" directional=\"true\"/>\n";
  s.static_bodies = add_bodies(x, static_pieces, c.pieces_per_body, "s", "static", "    ");
  x += "    <body name=\"moving\" pos=\"" + vec(start.position) + "\" quat=\"" +
       quat(start.orientation) + "\">\n";
  x += "      <freejoint name=\"moving\"/>\n";
  x += "      <inertial pos=\"0 0 0\" mass=\"" + fmt("%.9g", c.mass) + "\" diaginertia=\"" +
       vec(Eigen::Vector3d::Constant(inertia)) + "\"/>\n";
  s.moving_bodies = add_bodies(x, moving_pieces, c.pieces_per_body, "m", "moving", "      ");
  x += "    </body>\n";
  if (c.mocap) {
    x += "    <body name=\"target\" mocap=\"true\" pos=\"" + vec(start.position) + "\" quat=\"" +
         quat(start.orientation) + "\">\n";
    x += "      <site name=\"target\" size=\"0.01\" rgba=\"0.2 0.8 0.2 0.5\"/>\n";
    x += "    </body>\n";
  }
  x += "  </worldbody>\n";
  if (c.mocap)
    x += "  <equality>\n    <weld name=\"drag\" body1=\"moving\" body2=\"target\" solref=\"" +
         fmt("%.9g", c.weld_timeconst) + " 1\"/>\n  </equality>\n";
  x += "</mujoco>\n";
  return s;
}

}  // namespace cmg::sim
