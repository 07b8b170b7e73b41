#include "render/tree_picture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace cmg {

namespace {

constexpr Rgb kBackground = {255, 255, 255};
constexpr Rgb kStaticPart = {196, 205, 220};
constexpr Rgb kMovingPart = {248, 208, 170};
constexpr Rgb kStart = {0, 150, 0};
constexpr Rgb kGoal = {210, 0, 0};
constexpr Rgb kText = {40, 40, 40};

// Insertion order 0..1 -> dark blue, teal, green, yellow (a perceptually ordered ramp).
Rgb order_colour(double t) {
  static constexpr std::array<Rgb, 5> stops = {
      {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};
  t = std::clamp(t, 0.0, 1.0) * (stops.size() - 1);
  const auto i = std::min<std::size_t>(static_cast<std::size_t>(t), stops.size() - 2);
  const double f = t - i;
  Rgb c;
  for (int k = 0; k < 3; ++k)
    c[k] = static_cast<std::uint8_t>(std::lround((1 - f) * stops[i][k] + f * stops[i + 1][k]));
  return c;
}

// One orthographic view: world axes (u, v) onto a square panel, v up.
struct View {
  int u, v;
  const char* label;
  Eigen::Vector2d lo;
  double scale;  // pixels per input unit
  int size;
  Eigen::Vector2d pixel(const Eigen::Vector3d& p) const {
    return {(p[u] - lo.x()) * scale, size - 1 - (p[v] - lo.y()) * scale};
  }
};

void fill_triangle(RgbImage& img, int x0, const std::array<Eigen::Vector2d, 3>& t, Rgb colour) {
  const double minx = std::floor(std::min({t[0].x(), t[1].x(), t[2].x()}));
  const double maxx = std::ceil(std::max({t[0].x(), t[1].x(), t[2].x()}));
  const double miny = std::floor(std::min({t[0].y(), t[1].y(), t[2].y()}));
  const double maxy = std::ceil(std::max({t[0].y(), t[1].y(), t[2].y()}));
  const int size = img.width / 3;
  const double area = (t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x();
  if (std::abs(area) < 1e-12) return;
  for (int y = std::max(0, int(miny)); y <= std::min(size - 1, int(maxy)); ++y)
    for (int x = std::max(0, int(minx)); x <= std::min(size - 1, int(maxx)); ++x) {
      const Eigen::Vector2d p(x + 0.5, y + 0.5);
      auto edge = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        return ((b - a).x() * (p - a).y() - (b - a).y() * (p - a).x()) / area;
      };
      if (edge(t[0], t[1]) >= 0 && edge(t[1], t[2]) >= 0 && edge(t[2], t[0]) >= 0) {
        std::uint8_t* px = img.at(x0 + x, y);
        px[0] = colour[0], px[1] = colour[1], px[2] = colour[2];
      }
    }
}

void draw_mesh(RgbImage& img, int x0, const View& view, const Mesh& mesh,
               const Eigen::Isometry3d& pose, Rgb colour) {
  std::vector<Eigen::Vector2d> px(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    px[i] = view.pixel(pose * mesh.vertices[i]);
  for (const auto& t : mesh.triangles)
    fill_triangle(img, x0, {px[t[0]], px[t[1]], px[t[2]]}, colour);
}

void dot(RgbImage& img, int x0, const Eigen::Vector2d& p, int radius, Rgb colour) {
  const int cx = static_cast<int>(std::floor(p.x())), cy = static_cast<int>(std::floor(p.y()));
  for (int y = cy - radius; y <= cy + radius; ++y)
    for (int x = cx - radius; x <= cx + radius; ++x) {
      if (x < 0 || y < 0 || x >= img.width / 3 || y >= img.width / 3) continue;
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) > radius * radius) continue;
      std::uint8_t* px = img.at(x0 + x, y);
      px[0] = colour[0], px[1] = colour[1], px[2] = colour[2];
    }
}

}  // namespace

RgbImage draw_tree_picture(const Mesh& static_world, const Mesh& moving,
                           const std::vector<Pose>& nodes, const Pose& goal,
                           const TreePictureConfig& config) {
  const int n = config.panel_size;
  constexpr int kCaption = 28;  // a band under the views
  RgbImage img(3 * n, n + kCaption, kBackground);
  if (nodes.empty()) return img;
  const Eigen::Vector3d centroid = moving.centroid();
  std::vector<Eigen::Vector3d> points;
  points.reserve(nodes.size());
  for (const auto& q : nodes) points.push_back(q.isometry() * centroid);
  // Frame the static part and every node (the goal may lie far off: it is marked at the edge).
  Eigen::AlignedBox3d box = static_world.bounds();
  for (const auto& p : points) box.extend(p);
  const Eigen::Vector3d extent = box.sizes();
  const double side = std::max(extent.maxCoeff(), 1e-9) * 1.08;
  const Eigen::Vector3d centre = box.center();
  const std::array<std::array<int, 2>, 3> axes = {{{0, 1}, {0, 2}, {1, 2}}};
  const char* labels[] = {"top (x-y)", "front (x-z)", "side (y-z)"};
  for (int k = 0; k < 3; ++k) {
    const int x0 = k * n;
    View view{axes[k][0],
              axes[k][1],
              labels[k],
              Eigen::Vector2d(centre[axes[k][0]] - side / 2, centre[axes[k][1]] - side / 2),
              (n - 1) / side,
              n};
    draw_mesh(img, x0, view, static_world, Eigen::Isometry3d::Identity(), kStaticPart);
    draw_mesh(img, x0, view, moving, nodes.front().isometry(), kMovingPart);
    const double last = std::max<double>(1, points.size() - 1);
    for (std::size_t i = 0; i < points.size(); ++i)
      dot(img, x0, view.pixel(points[i]), 1, order_colour(i / last));
    Eigen::Vector2d g = view.pixel(goal.isometry() * centroid);
    g = g.cwiseMax(Eigen::Vector2d::Constant(4)).cwiseMin(Eigen::Vector2d::Constant(n - 5));
    dot(img, x0, g, 4, kGoal);
    dot(img, x0, view.pixel(points.front()), 4, kStart);
    draw_text(img, x0 + 6, 6, view.label, kText, 2);
    fill_rect(img, x0 + n - 1, 0, 1, n, {160, 160, 160});
  }
  const std::string caption =
      std::to_string(nodes.size()) + " nodes, first dark blue, last yellow; start green, goal red";
  fill_rect(img, 0, n, 3 * n, 1, {160, 160, 160});
  draw_text(img, 6, n + 7, caption, kText, 2);
  return img;
}

void write_tree_picture(const Problem& problem, const Normalization& norm,
                        const std::vector<Config>& tree, const std::filesystem::path& file) {
  std::vector<Pose> nodes;
  nodes.reserve(tree.size());
  for (const auto& q : tree) nodes.push_back(norm.to_world(config_to_pose(q)));
  write_png(draw_tree_picture(problem.static_mesh.transformed(problem.static_pose.isometry()),
                              problem.moving_mesh, nodes, problem.goal),
            file);
}

}  // namespace cmg
