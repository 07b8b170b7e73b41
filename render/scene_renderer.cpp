#include "render/scene_renderer.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <mutex>
#include <stdexcept>

namespace cmg {

namespace {

// ---- process-wide GL context -------------------------------------------------------------------

std::mutex& gl_mutex() {
  static std::mutex m;
  return m;
}

[[noreturn]] void mujoco_error(const char* message) {
  throw std::runtime_error(std::string("MuJoCo: ") + message);
}

void mujoco_warning(const char* message) {
  std::cerr << "warning: MuJoCo: " << message << "\n";
}

// Creates the OSMesa context on first use and makes it current on the calling thread. Rendering
// goes to MuJoCo's own framebuffer object, so the context's window buffer stays tiny.
void make_current() {
  static OSMesaContext context = nullptr;
  static unsigned char window[16 * 16 * 4];
  if (!context) {
    mju_user_error = mujoco_error;
    mju_user_warning = mujoco_warning;
    context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
    if (!context) throw std::runtime_error("OSMesaCreateContextExt failed");
  }
  if (!OSMesaMakeCurrent(context, window, GL_UNSIGNED_BYTE, 16, 16))
    throw std::runtime_error("OSMesaMakeCurrent failed");
}

// ---- MJCF --------------------------------------------------------------------------------------

void add_floats(std::string& out, const double* v, int n) {
  char buf[48];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.7g ", v[i]);
    out += buf;
  }
}

std::string vec3(const Eigen::Vector3d& v) {
  std::string s;
  add_floats(s, v.data(), 3);
  s.pop_back();
  return s;
}

template <class A>
std::string colour(const A& a, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) {
    char buf[16];
    std::snprintf(buf, sizeof buf, i ? " %.4g" : "%.4g", static_cast<double>(a[i]));
    s += buf;
  }
  return s;
}

// <mesh> split along creases: a triangle corner gets its own vertex unless the triangles around
// that vertex within the crease angle of this one give the same normal as a corner already
// emitted. MuJoCo then computes smooth vertex normals, which are flat across sharp edges.
void append_mesh(std::string& xml, const char* name, const Mesh& mesh, double crease_degrees) {
  const std::size_t nt = mesh.triangles.size(), nv = mesh.vertices.size();
  std::vector<Eigen::Vector3d> area_normal(nt), unit(nt);
  std::vector<int> count(nv + 1, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& f = mesh.triangles[t];
    area_normal[t] = (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                         .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    const double len = area_normal[t].norm();
    unit[t] = len > 0 ? Eigen::Vector3d(area_normal[t] / len) : Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) ++count[f[k] + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) count[v + 1] += count[v];
  std::vector<int> adjacent(count[nv]), fill(count.begin(), count.end() - 1);
  for (std::size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) adjacent[fill[mesh.triangles[t][k]]++] = static_cast<int>(t);

  const double cos_crease = std::cos(crease_degrees * M_PI / 180.0);
  std::vector<std::vector<std::pair<Eigen::Vector3d, int>>> emitted(nv);
  std::string verts, faces;
  int next = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    if (unit[t].isZero()) continue;
    int corner[3];
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.triangles[t][k];
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      for (int a = count[v]; a < count[v + 1]; ++a)
        if (unit[t].dot(unit[adjacent[a]]) >= cos_crease) n += area_normal[adjacent[a]];
      n.normalize();
      corner[k] = -1;
      for (const auto& [en, index] : emitted[v])
        if ((en - n).squaredNorm() < 1e-12) corner[k] = index;
      if (corner[k] < 0) {
        corner[k] = next++;
        emitted[v].emplace_back(n, corner[k]);
        add_floats(verts, mesh.vertices[v].data(), 3);
      }
    }
    faces += std::to_string(corner[0]) + ' ' + std::to_string(corner[1]) + ' ' +
             std::to_string(corner[2]) + ' ';
  }
  xml += std::string("    <mesh name=\"") + name + "\" vertex=\"" + verts + "\" face=\"" + faces +
         "\"/>\n";
}

// Key light from the camera's upper left, fill light from its right: fixed to the camera.
Eigen::Vector3d key_light(const RenderCamera& cam) {
  return (cam.forward() + 0.7 * cam.right() - 1.1 * cam.up()).normalized();
}
Eigen::Vector3d fill_light(const RenderCamera& cam) {
  return (cam.forward() - 1.0 * cam.right() - 0.2 * cam.up()).normalized();
}

}  // namespace

std::string scene_mjcf(const Mesh& static_part, const Mesh& moving_part, const RenderCamera& cam,
                       const RenderConfig& c) {
  const double r = cam.radius;
  const Eigen::Vector3d key = key_light(cam), fill = fill_light(cam);
  std::string x;
  x += "<mujoco model=\"cmg_render\">\n  <compiler convexhull=\"false\"/>\n";
  x += "  <statistic center=\"" + vec3(cam.lookat) + "\" extent=\"" + std::to_string(r) + "\"/>\n";
  x += "  <visual>\n    <global offwidth=\"" + std::to_string(c.width) + "\" offheight=\"" +
       std::to_string(c.height) + "\" fovy=\"" + std::to_string(c.fovy) + "\"/>\n";
  x += "    <quality shadowsize=\"" + std::to_string(c.shadow_size) + "\" offsamples=\"" +
       std::to_string(c.msaa) + "\"/>\n";
  x += "    <headlight ambient=\"0.28 0.28 0.28\" diffuse=\"0.32 0.32 0.32\" "
       "specular=\"0.1 0.1 0.1\"/>\n";
  x += "    <map znear=\"0.01\" zfar=\"" + std::to_string(4.0 + cam.distance / r) + "\"/>\n";
  x += "  </visual>\n  <asset>\n";
  x += "    <texture type=\"skybox\" builtin=\"gradient\" rgb1=\"" + colour(c.background_top, 3) +
       "\" rgb2=\"" + colour(c.background_bottom, 3) + "\" width=\"256\" height=\"256\"/>\n";
  x += "    <material name=\"static\" rgba=\"" + colour(c.static_rgba, 4) +
       "\" specular=\"0.35\" shininess=\"0.4\"/>\n";
  x += "    <material name=\"moving\" rgba=\"" + colour(c.moving_rgba, 4) +
       "\" specular=\"0.35\" shininess=\"0.4\"/>\n";
  append_mesh(x, "static", static_part, c.crease_degrees);
  append_mesh(x, "moving", moving_part, c.crease_degrees);
  x += "  </asset>\n  <worldbody>\n";
  x += "    <light name=\"key\" directional=\"true\" castshadow=\"" +
       std::string(c.shadows ? "true" : "false") + "\" pos=\"" + vec3(cam.lookat - 3 * r * key) +
       "\" dir=\"" + vec3(key) + "\" diffuse=\"0.55 0.55 0.55\" specular=\"0.3 0.3 0.3\"/>\n";
  x += "    <light name=\"fill\" directional=\"true\" castshadow=\"false\" pos=\"" +
       vec3(cam.lookat - 3 * r * fill) + "\" dir=\"" + vec3(fill) +
       "\" diffuse=\"0.22 0.22 0.22\" specular=\"0 0 0\"/>\n";
  x += "    <geom name=\"static\" type=\"mesh\" mesh=\"static\" material=\"static\" "
       "contype=\"0\" conaffinity=\"0\"/>\n";
  x += "    <body name=\"moving\" mocap=\"true\">\n      <geom name=\"moving\" type=\"mesh\" "
       "mesh=\"moving\" material=\"moving\" contype=\"0\" conaffinity=\"0\"/>\n    </body>\n";
  x += "  </worldbody>\n</mujoco>\n";
  return x;
}

struct SceneRenderer::Impl {
  mjModel* model = nullptr;
  mjData* data = nullptr;
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext context;
  bool scene_made = false, context_made = false;
  std::vector<unsigned char> rgba;
  double marker_radius = 0.01;
  int max_markers = 2000;  ///< grown by render() to a frame's marker count
  bool shadows = true;

  // The scene with room for the model's geoms and max_markers contact markers.
  void make_scene() {
    if (scene_made) mjv_freeScene(&scene);
    mjv_defaultScene(&scene);
    mjv_makeScene(model, &scene, 16 + max_markers);
    scene_made = true;
    scene.flags[mjRND_SHADOW] = shadows ? 1 : 0;
    scene.flags[mjRND_SKYBOX] = backdrop ? 0 : 1;
  }

  bool backdrop = true;  // background composited here (skybox only for transparent parts)
  std::array<float, 3> top{}, bottom{};

  // Points the free camera and moves with it what the MJCF sized by the first camera: the
  // lights (fixed to the camera), the clipping planes and the directional shadow map's extent
  // (both scaled by stat.extent), and the contact markers' size.
  void apply(const RenderCamera& cam) {
    for (int i = 0; i < 3; ++i) camera.lookat[i] = cam.lookat[i];
    camera.distance = cam.distance;
    camera.azimuth = cam.azimuth;
    camera.elevation = cam.elevation;
    const double r = cam.radius;
    model->stat.extent = r;
    for (int i = 0; i < 3; ++i) model->stat.center[i] = cam.lookat[i];
    model->vis.map.zfar = static_cast<float>(4.0 + cam.distance / r);
    const Eigen::Vector3d dirs[2] = {key_light(cam), fill_light(cam)};
    for (int l = 0; l < std::min(2, model->nlight); ++l)
      for (int i = 0; i < 3; ++i) {
        model->light_pos[3 * l + i] = cam.lookat[i] - 3 * r * dirs[l][i];
        model->light_dir[3 * l + i] = dirs[l][i];
      }
    mj_camlight(model, data);
    if (context_made) context.shadowClip = static_cast<float>(r * model->vis.map.shadowclip);
    // Markers about 3 pixels across at the look-at distance.
    marker_radius = 1.5 * 2.0 * std::tan(cam.fovy * M_PI / 360.0) * cam.distance / cam.height;
  }

  // Resolves the multisampled buffer and reads RGBA (rows bottom-up). The clear leaves alpha 0,
  // so alpha is each pixel's coverage by geometry.
  void read_rgba(int w, int h) {
    if (context.offSamples > 0) {
      glBindFramebuffer(GL_READ_FRAMEBUFFER, context.offFBO);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, context.offFBO_r);
      glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
      glBindFramebuffer(GL_READ_FRAMEBUFFER, context.offFBO_r);
    } else {
      glBindFramebuffer(GL_READ_FRAMEBUFFER, context.offFBO);
    }
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    mjr_restoreBuffer(&context);
  }

  // Top-down copy; with the backdrop, colour = rgb + (1 - alpha) * gradient (rgb is
  // premultiplied: geometry was drawn over transparent black).
  void composite(RgbImage& out) const {
    const int w = out.width, h = out.height;
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* src = &rgba[static_cast<std::size_t>(h - 1 - y) * w * 4];
      std::uint8_t* dst = out.at(0, y);
      const float t = h > 1 ? static_cast<float>(y) / (h - 1) : 0.0f;
      int bg[3];
      for (int c = 0; c < 3; ++c)
        bg[c] = static_cast<int>(255.0f * ((1 - t) * top[c] + t * bottom[c]) + 0.5f);
      for (int x = 0; x < w; ++x, src += 4, dst += 3) {
        const int keep = backdrop ? 255 - src[3] : 0;
        for (int c = 0; c < 3; ++c)
          dst[c] = static_cast<std::uint8_t>(std::min(255, src[c] + (keep * bg[c] + 127) / 255));
      }
    }
  }

  ~Impl() {
    std::lock_guard<std::mutex> lock(gl_mutex());
    try {
      make_current();
    } catch (...) {
    }
    if (context_made) mjr_freeContext(&context);
    if (scene_made) mjv_freeScene(&scene);
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
  }
};

SceneRenderer::SceneRenderer(const Mesh& static_part, const Mesh& moving_part,
                             const RenderCamera& camera, const RenderConfig& config)
    : impl_(std::make_unique<Impl>()), camera_(camera) {
  validate(config);
  const std::string xml = scene_mjcf(static_part, moving_part, camera, config);
  std::lock_guard<std::mutex> lock(gl_mutex());
  make_current();
  Impl& s = *impl_;
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  if (mj_makeEmptyFileVFS(&vfs, "scene.xml", static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("MuJoCo VFS: cannot add scene.xml");
  std::memcpy(vfs.filedata[mj_findFileVFS(&vfs, "scene.xml")], xml.data(), xml.size());
  char error[1000] = "";
  s.model = mj_loadXML("scene.xml", &vfs, error, sizeof error);
  mj_deleteVFS(&vfs);
  if (!s.model) throw std::runtime_error(std::string("MuJoCo could not load the scene: ") + error);
  s.data = mj_makeData(s.model);
  mj_forward(s.model, s.data);  // world lights' positions; frames only need mj_kinematics
  mjv_defaultScene(&s.scene);
  mjv_defaultCamera(&s.camera);
  mjv_defaultOption(&s.option);
  mjr_defaultContext(&s.context);
  mjr_makeContext(s.model, &s.context, mjFONTSCALE_50);
  s.context_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &s.context);
  if (s.context.currentBuffer != mjFB_OFFSCREEN || s.context.offWidth < config.width ||
      s.context.offHeight < config.height)
    throw std::runtime_error("MuJoCo off-screen buffer unavailable at " +
                             std::to_string(config.width) + "x" + std::to_string(config.height));
  s.shadows = config.shadows;
  s.camera.type = mjCAMERA_FREE;
  s.apply(camera);
  s.rgba.resize(static_cast<std::size_t>(camera.width) * camera.height * 4);
  s.backdrop = config.static_rgba[3] >= 1.0f && config.moving_rgba[3] >= 1.0f;
  s.top = config.background_top;
  s.bottom = config.background_bottom;
  s.make_scene();  // with the flags chosen above
}

SceneRenderer::~SceneRenderer() = default;

void SceneRenderer::set_camera(const RenderCamera& camera) {
  if (camera.width != camera_.width || camera.height != camera_.height)
    throw std::invalid_argument("SceneRenderer::set_camera: the frame size is fixed");
  std::lock_guard<std::mutex> lock(gl_mutex());
  camera_ = camera;
  impl_->apply(camera);
}

void SceneRenderer::render(const Pose& pose, RgbImage& out,
                           const std::vector<Eigen::Vector3f>& markers) {
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(gl_mutex());
  make_current();
  for (int i = 0; i < 3; ++i) s.data->mocap_pos[i] = pose.position[i];
  const Eigen::Quaterniond q = pose.orientation.normalized();
  s.data->mocap_quat[0] = q.w();
  s.data->mocap_quat[1] = q.x();
  s.data->mocap_quat[2] = q.y();
  s.data->mocap_quat[3] = q.z();
  mj_kinematics(s.model, s.data);
  // Room for every marker: the scene is made again, larger, when a frame has more contacts.
  if (markers.size() > static_cast<std::size_t>(s.max_markers)) {
    s.max_markers = static_cast<int>(markers.size() + markers.size() / 4);
    s.make_scene();
  }
  mjv_updateScene(s.model, s.data, &s.option, nullptr, &s.camera, mjCAT_ALL, &s.scene);
  const float red[4] = {0.85f, 0.05f, 0.05f, 1.0f};
  for (std::size_t i = 0; i < markers.size() && s.scene.ngeom < s.scene.maxgeom; ++i) {
    const mjtNum size[3] = {s.marker_radius, s.marker_radius, s.marker_radius};
    const mjtNum pos[3] = {markers[i].x(), markers[i].y(), markers[i].z()};
    mjv_initGeom(&s.scene.geoms[s.scene.ngeom++], mjGEOM_SPHERE, size, pos, nullptr, red);
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &s.context);
  const mjrRect viewport = {0, 0, camera_.width, camera_.height};
  mjr_render(viewport, &s.scene, &s.context);
  s.read_rgba(camera_.width, camera_.height);
  if (out.width != camera_.width || out.height != camera_.height)
    out = RgbImage(camera_.width, camera_.height);
  s.composite(out);
}

}  // namespace cmg
