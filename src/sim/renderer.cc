#include "sim/renderer.h"

#include "common/hash.h"
#include "common/units.h"

#include <GL/osmesa.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>

namespace travsim::sim {

CameraKind parseCameraKind(const std::string& name) {
  if (name == "chase") return CameraKind::Chase;
  if (name == "top") return CameraKind::Top;
  if (name == "side") return CameraKind::Side;
  if (name == "free") return CameraKind::Free;
  throw SimError("unknown camera '" + name + "' (valid: chase, top, side, free)");
}

namespace {

struct Rgb {
  double r, g, b;
};
Rgb mix(Rgb a, Rgb b, double t) { return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t}; }

// The ground's texture, over the whole terrain: materials by height and slope — grass-green low
// ground, brown soil in between, pale gravel high up, dark rock from 20 to 40 deg of slope — each with
// its own grain (texel noise, patchier for grass), unknown cells grey-violet, and a dark line on every
// tile edge (tiles counted from the north-west corner, as terrain::TileGrid does) so a reader can
// count tiles. MuJoCo's lighting adds the relief's shading. The grain is a fixed hash of the texel:
// the same terrain always looks the same (datasets randomise the light, not the ground).
int groundTexture(const mjModel* m, const World& w) {
  const int mat = m->geom_matid[w.terrain_geom];
  return mat < 0 ? -1 : m->mat_texid[mat];
}

void paintGround(mjModel* m, const World& w, double tile_m) {
  const int tex = groundTexture(m, w);
  if (tex < 0 || m->tex_type[tex] != mjTEXTURE_2D) return;
  const int tw = m->tex_width[tex], th = m->tex_height[tex];
  mjtByte* rgb = m->tex_rgb + m->tex_adr[tex];
  const terrain::Heightmap& map = w.terrain;
  const auto& g = map.geometry;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (Eigen::Index i = 0; i < map.elevation_m.size(); ++i)
    if (const float v = map.elevation_m.data()[i]; !std::isnan(v)) lo = std::min<double>(lo, v), hi = std::max<double>(hi, v);
  const double span = std::max(hi - lo, 1e-6);
  const Rgb grass{0.36, 0.50, 0.24}, soil{0.58, 0.47, 0.33}, gravel{0.80, 0.78, 0.72}, rock{0.38, 0.33, 0.30},
      unknown{0.47, 0.44, 0.56};
  // Texel grain in [-1, 1]: one hash per texel, and one per 4 x 4 block for grass's tufts.
  auto grain = [](int i, int j) {
    return static_cast<double>(mix64((static_cast<std::uint64_t>(j) << 32) ^ static_cast<std::uint32_t>(i)) >> 11) * 0x1.0p-52 - 1.0;
  };
  const double du = g.widthM() / tw, dv = g.heightM() / th, h = g.resolution_m;
  for (int j = 0; j < th; ++j) {
    const double from_north = (j + 0.5) * dv, y = g.heightM() - from_north;  // texture row 0: north
    const bool row_edge = std::fmod(from_north, tile_m) < dv;
    for (int i = 0; i < tw; ++i) {
      const double x = (i + 0.5) * du;
      const double z = terrain::heightAt(map, x, y);
      Rgb c = unknown;
      if (!std::isnan(z)) {
        const double t = (z - lo) / span;
        const double g = grain(i, j), tuft = grain(i / 4, j / 4);
        const double w_grass = std::clamp(1.0 - 2.5 * t, 0.0, 1.0), w_gravel = std::clamp(2.5 * t - 1.5, 0.0, 1.0);
        c = mix(mix(soil, grass, w_grass), gravel, w_gravel);
        const double texture = 1.0 + 0.05 * g + w_grass * 0.07 * tuft + w_gravel * 0.05 * g;
        c = {c.r * texture, c.g * texture, c.b * texture};
        const double gx = (terrain::heightAt(map, x + h, y) - terrain::heightAt(map, x - h, y)) / (2 * h);
        const double gy = (terrain::heightAt(map, x, y + h) - terrain::heightAt(map, x, y - h)) / (2 * h);
        if (std::isfinite(gx) && std::isfinite(gy)) {
          const double slope_deg = std::atan(std::hypot(gx, gy)) * 180 / kPi;
          const Rgb rough{rock.r * (1 + 0.08 * g), rock.g * (1 + 0.08 * g), rock.b * (1 + 0.08 * g)};
          c = mix(c, rough, std::clamp((slope_deg - 20) / 20, 0.0, 1.0));
        }
      }
      const double edge = (row_edge || std::fmod(x, tile_m) < du) ? 0.55 : 1.0;
      mjtByte* p = rgb + 3 * (static_cast<size_t>(j) * tw + i);  // on an hfield, texture row 0 lies north
      p[0] = static_cast<mjtByte>(std::clamp(std::lround(255 * c.r * edge), 0L, 255L));
      p[1] = static_cast<mjtByte>(std::clamp(std::lround(255 * c.g * edge), 0L, 255L));
      p[2] = static_cast<mjtByte>(std::clamp(std::lround(255 * c.b * edge), 0L, 255L));
    }
  }
}

}  // namespace

struct Renderer::Impl {
  const World& world;
  ModelPtr model;  // its own copy: the buffer size and samples it sets must not touch the shared model
  int width, height;
  Quality quality;
  double tile_m;
  OSMesaContext gl = nullptr;
  std::vector<std::uint8_t> buffer;  // OSMesa's default framebuffer (RGBA)
  mjvScene scene;
  mjrContext context;
  mjvOption option;

  Impl(const World& w, int wd, int ht, Quality q, double tile)
      : world(w), model(copyModel(w)), width(wd), height(ht), quality(q), tile_m(tile) {}
};

// Making and freeing GL contexts one thread at a time: MuJoCo's GL loader keeps its extension list in
// globals that each mjr_makeContext frees and refills, so renderers built at once in several threads
// (render dataset's workers) could corrupt the heap. Drawing stays parallel.
namespace {
std::mutex& contextMutex() {
  static std::mutex m;
  return m;
}
}  // namespace

Renderer::Renderer(const World& world, int width, int height, Quality quality, double tile_m)
    : impl_(std::make_unique<Impl>(world, width, height, quality, tile_m)) {
  if (width < 16 || height < 16 || width > 4096 || height > 4096)
    throw SimError("image size " + std::to_string(width) + " x " + std::to_string(height) + " is outside 16..4096");
  if (!(tile_m > 0 && tile_m <= 100)) throw SimError("render: tile size " + std::to_string(tile_m) + " m is outside (0, 100]");
  Impl& r = *impl_;
  const std::lock_guard<std::mutex> lock(contextMutex());
  r.gl = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!r.gl) throw SimError("cannot create an OSMesa context (is libosmesa6 installed?)");
  r.buffer.assign(static_cast<size_t>(width) * height * 4, 0);
  if (!OSMesaMakeCurrent(r.gl, r.buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
    OSMesaDestroyContext(r.gl);
    throw SimError("cannot make the OSMesa context current");
  }
  mjModel* m = r.model.get();
  paintGround(m, world, tile_m);
  // MuJoCo's off-screen buffer takes its size from the model; make it fit this renderer.
  m->vis.global.offwidth = std::max(m->vis.global.offwidth, width);
  m->vis.global.offheight = std::max(m->vis.global.offheight, height);
  m->vis.quality.offsamples = quality == Quality::Figure ? 4 : 0;
  mjv_defaultScene(&r.scene);
  mjv_defaultOption(&r.option);
  mjr_defaultContext(&r.context);
  mjv_makeScene(m, &r.scene, 4000);
  mjr_makeContext(m, &r.context, mjFONTSCALE_100);  // uploads the hfield as it is now
  mjr_setBuffer(mjFB_OFFSCREEN, &r.context);
  if (r.context.currentBuffer != mjFB_OFFSCREEN) throw SimError("MuJoCo's off-screen buffer is not supported here");
  const bool fancy = quality == Quality::Figure;
  r.scene.flags[mjRND_SHADOW] = fancy;
  r.scene.flags[mjRND_REFLECTION] = fancy;
  r.scene.flags[mjRND_SKYBOX] = 1;
}

Renderer::~Renderer() {
  if (!impl_) return;
  const std::lock_guard<std::mutex> lock(contextMutex());
  // Its own context current: freed on another renderer's, the GL names would delete that one's objects.
  if (impl_->gl) OSMesaMakeCurrent(impl_->gl, impl_->buffer.data(), GL_UNSIGNED_BYTE, impl_->width, impl_->height);
  mjr_freeContext(&impl_->context);
  mjv_freeScene(&impl_->scene);
  if (impl_->gl) OSMesaDestroyContext(impl_->gl);
}

void Renderer::terrainChanged() {
  OSMesaMakeCurrent(impl_->gl, impl_->buffer.data(), GL_UNSIGNED_BYTE, impl_->width, impl_->height);
  // uploadTerrain changed the shared model's heights: bring the copy's along, then the GPU's.
  mjModel* own = impl_->model.get();
  const mjModel* shared = impl_->world.model();
  std::copy(shared->hfield_data, shared->hfield_data + shared->nhfielddata, own->hfield_data);
  std::copy(shared->geom_pos, shared->geom_pos + 3 * shared->ngeom, own->geom_pos);
  std::copy(shared->geom_rbound, shared->geom_rbound + shared->ngeom, own->geom_rbound);
  std::copy(shared->hfield_size, shared->hfield_size + 4 * shared->nhfield, own->hfield_size);
  mjr_uploadHField(own, &impl_->context, 0);
  paintGround(own, impl_->world, impl_->tile_m);
  if (const int tex = groundTexture(own, impl_->world); tex >= 0) mjr_uploadTexture(own, &impl_->context, tex);
}

Image Renderer::render(mjData* d, const CameraSpec& spec) {
  Impl& r = *impl_;
  OSMesaMakeCurrent(r.gl, r.buffer.data(), GL_UNSIGNED_BYTE, r.width, r.height);
  const mjModel* m = r.model.get();
  mj_forward(m, d);
  const BaseState s = baseState(r.world, d);
  mjvCamera cam;
  mjv_defaultCamera(&cam);
  cam.type = mjCAMERA_FREE;
  const double yaw_deg = s.yaw * 180.0 / kPi;
  const double scale = std::max(r.world.robot.footprint_m[0], 0.5);
  switch (spec.kind) {
    case CameraKind::Chase:  // behind and above the robot, looking along its heading
      cam.lookat[0] = s.x, cam.lookat[1] = s.y, cam.lookat[2] = s.z;
      cam.distance = 3.0 * scale, cam.azimuth = yaw_deg, cam.elevation = -22;
      break;
    case CameraKind::Side:
      cam.lookat[0] = s.x, cam.lookat[1] = s.y, cam.lookat[2] = s.z;
      cam.distance = 3.0 * scale, cam.azimuth = yaw_deg + 90, cam.elevation = -8;
      break;
    case CameraKind::Top: {
      const auto& g = r.world.terrain.geometry;
      cam.lookat[0] = 0.5 * g.widthM(), cam.lookat[1] = 0.5 * g.heightM(), cam.lookat[2] = m->geom_pos[3 * r.world.terrain_geom + 2];
      cam.distance = 1.1 * std::max(g.widthM(), g.heightM() * r.width / r.height) / (2 * std::tan(m->vis.global.fovy * kPi / 360));
      cam.azimuth = 90, cam.elevation = -90;
      break;
    }
    case CameraKind::Free:
      std::copy(spec.lookat, spec.lookat + 3, cam.lookat);
      cam.distance = spec.distance_m, cam.azimuth = spec.azimuth_deg, cam.elevation = spec.elevation_deg;
      break;
  }
  mjv_updateScene(m, d, &r.option, nullptr, &cam, mjCAT_ALL, &r.scene);
  const mjrRect viewport{0, 0, r.width, r.height};
  mjr_render(viewport, &r.scene, &r.context);
  Image img;
  img.width = r.width, img.height = r.height;
  img.rgb.resize(static_cast<size_t>(r.width) * r.height * 3);
  std::vector<std::uint8_t> flipped(img.rgb.size());
  mjr_readPixels(flipped.data(), nullptr, viewport, &r.context);
  const size_t row = static_cast<size_t>(r.width) * 3;  // OpenGL rows start at the bottom
  for (int y = 0; y < r.height; ++y)
    std::copy_n(flipped.data() + (r.height - 1 - y) * row, row, img.rgb.data() + y * row);
  return img;
}

void Renderer::setSun(const double direction[3], double intensity) {
  mjModel* m = impl_->model.get();
  const int sun = mj_name2id(m, mjOBJ_LIGHT, "sun");
  if (sun < 0) return;
  const double n = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2]);
  if (!(n > 0)) throw SimError("setSun: the direction must not be zero");
  for (int k = 0; k < 3; ++k) {
    m->light_dir[3 * sun + k] = direction[k] / n;
    m->light_diffuse[3 * sun + k] = static_cast<float>(std::clamp(intensity, 0.0, 1.0));
  }
}

DepthImage Renderer::renderPinhole(mjData* d, const PinholeCamera& pc, bool segmentation) {
  Impl& r = *impl_;
  OSMesaMakeCurrent(r.gl, r.buffer.data(), GL_UNSIGNED_BYTE, r.width, r.height);
  mjModel* m = r.model.get();
  const float fovy_before = m->vis.global.fovy;  // the other cameras keep the model's
  m->vis.global.fovy = static_cast<float>(pc.vfov_deg);
  mj_forward(m, d);
  mjvCamera cam;
  mjv_defaultCamera(&cam);
  cam.type = mjCAMERA_FREE;
  // MuJoCo's free camera sits `distance` behind `lookat` along its viewing direction.
  const double c = std::cos(pc.pitch_down_rad);
  const double fwd[3] = {c * std::cos(pc.yaw_rad), c * std::sin(pc.yaw_rad), -std::sin(pc.pitch_down_rad)};
  cam.distance = 1.0;
  cam.lookat[0] = pc.x_m + fwd[0], cam.lookat[1] = pc.y_m + fwd[1], cam.lookat[2] = pc.z_m + fwd[2];
  cam.azimuth = pc.yaw_rad * 180 / kPi, cam.elevation = -pc.pitch_down_rad * 180 / kPi;
  mjv_updateScene(m, d, &r.option, nullptr, &cam, mjCAT_ALL, &r.scene);
  const mjrRect viewport{0, 0, r.width, r.height};
  mjr_render(viewport, &r.scene, &r.context);
  m->vis.global.fovy = fovy_before;
  DepthImage out;
  out.rgb.width = r.width, out.rgb.height = r.height;
  out.rgb.rgb.resize(static_cast<size_t>(r.width) * r.height * 3);
  std::vector<std::uint8_t> rgb(out.rgb.rgb.size());
  std::vector<float> depth(static_cast<size_t>(r.width) * r.height);
  mjr_readPixels(rgb.data(), depth.data(), viewport, &r.context);
  // The depth buffer holds OpenGL's window depth; MuJoCo's clip planes are znear, zfar x extent.
  const double extent = m->stat.extent, znear = m->vis.map.znear * extent, zfar = m->vis.map.zfar * extent;
  // The skybox writes depth too, far beyond the terrain: anything farther than the terrain's
  // diagonal from a camera over it is sky (no return).
  const auto& g = r.world.terrain.geometry;
  const double beyond = std::sqrt(g.widthM() * g.widthM() + g.heightM() * g.heightM() + 4 * m->hfield_size[2] * m->hfield_size[2]) + 1.0;
  out.depth_m.resize(depth.size());
  const size_t row = static_cast<size_t>(r.width) * 3;
  for (int y = 0; y < r.height; ++y) {
    const int src = r.height - 1 - y;  // OpenGL rows start at the bottom
    std::copy_n(rgb.data() + src * row, row, out.rgb.rgb.data() + y * row);
    for (int x = 0; x < r.width; ++x) {
      const double w = depth[static_cast<size_t>(src) * r.width + x];
      const double ndc = 2 * w - 1;
      const double z = 2 * znear * zfar / (zfar + znear - ndc * (zfar - znear));
      out.depth_m[static_cast<size_t>(y) * r.width + x] = w >= 1.0 || z > beyond ? 0.0f : static_cast<float>(z);
    }
  }
  if (segmentation) {
    // Each scene geom drawn in the colour segid + 1 (MuJoCo's IDCOLOR); no lighting, no sky. Only the
    // robot's geoms are drawn: the hfield's triangles are most of a pass's cost, and a pixel shows a
    // robot geom exactly where that geom's depth is the full scene's (the same triangles rasterised
    // the same way), the terrain where anything else was hit.
    std::vector<int> geom_of_segid(static_cast<size_t>(r.scene.ngeom) + 1, -1);
    int kept = 0;
    for (int i = 0; i < r.scene.ngeom; ++i) {
      const mjvGeom& g = r.scene.geoms[i];
      if (g.objtype == mjOBJ_GEOM && g.segid >= 0 && g.segid < r.scene.ngeom) geom_of_segid[static_cast<size_t>(g.segid)] = g.objid;
      if (!(g.objtype == mjOBJ_GEOM && g.objid == r.world.terrain_geom)) r.scene.geoms[kept++] = g;
    }
    const int ngeom = r.scene.ngeom;
    r.scene.ngeom = kept;  // the next mjv_updateScene fills the scene again
    const mjtByte shadow = r.scene.flags[mjRND_SHADOW], reflection = r.scene.flags[mjRND_REFLECTION], sky = r.scene.flags[mjRND_SKYBOX];
    r.scene.flags[mjRND_SEGMENT] = 1, r.scene.flags[mjRND_IDCOLOR] = 1;
    r.scene.flags[mjRND_SHADOW] = 0, r.scene.flags[mjRND_REFLECTION] = 0, r.scene.flags[mjRND_SKYBOX] = 0;
    mjr_render(viewport, &r.scene, &r.context);
    std::vector<float> robot_depth(depth.size());
    mjr_readPixels(rgb.data(), robot_depth.data(), viewport, &r.context);
    r.scene.flags[mjRND_SEGMENT] = 0, r.scene.flags[mjRND_IDCOLOR] = 0;
    r.scene.flags[mjRND_SHADOW] = shadow, r.scene.flags[mjRND_REFLECTION] = reflection, r.scene.flags[mjRND_SKYBOX] = sky;
    out.geom.assign(depth.size(), -1);
    for (int y = 0; y < r.height; ++y) {
      const int src = r.height - 1 - y;
      for (int x = 0; x < r.width; ++x) {
        const size_t at = static_cast<size_t>(src) * r.width + x, to = static_cast<size_t>(y) * r.width + x;
        const std::uint8_t* p = rgb.data() + at * 3;
        const int id = p[0] + (p[1] << 8) + (p[2] << 16) - 1;
        if (id >= 0 && id < ngeom && robot_depth[at] < 1.0f && robot_depth[at] <= depth[at]) out.geom[to] = geom_of_segid[static_cast<size_t>(id)];
        else if (out.depth_m[to] > 0) out.geom[to] = r.world.terrain_geom;
      }
    }
  }
  out.fy = 0.5 * r.height / std::tan(0.5 * pc.vfov_deg * kPi / 180);
  out.fx = out.fy;
  out.cx = 0.5 * r.width, out.cy = 0.5 * r.height;
  return out;
}

namespace {

// One image through OpenCV's PNG encoder. Level 1 takes OpenCV's fast path (SUB filter, zlib's
// best speed: a 640 x 480 RGB frame in 6.5 ms against 12.6 ms with GDAL's adaptive filters).
void writePngMat(const std::string& path, const cv::Mat& image, int zlib_level) {
  std::error_code ec;
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  std::vector<int> params;
  if (zlib_level != 1) params = {cv::IMWRITE_PNG_COMPRESSION, std::clamp(zlib_level, 1, 9)};
  std::vector<std::uint8_t> png;  // encoded, then written: a PNG whatever the path's extension
  try {
    if (!cv::imencode(".png", image, png, params)) throw SimError(path + ": cannot encode the PNG");
  } catch (const cv::Exception& e) {
    throw SimError(path + ": cannot encode the PNG (" + e.what() + ")");
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  if (!out.flush()) throw SimError(path + ": cannot write the PNG (" + std::strerror(errno) + ")");
}

}  // namespace

void writePng(const std::string& path, const Image& image, int zlib_level) {
  if (image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3) throw SimError(path + ": pixel count does not match the size");
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data())), bgr, cv::COLOR_RGB2BGR);
  writePngMat(path, bgr, zlib_level);
}

void writeGrayPng(const std::string& path, const std::vector<std::uint8_t>& pixels, int width, int height, int zlib_level) {
  if (pixels.size() != static_cast<size_t>(width) * height) throw SimError(path + ": pixel count does not match the size");
  writePngMat(path, cv::Mat(height, width, CV_8UC1, const_cast<std::uint8_t*>(pixels.data())), zlib_level);
}

void writeGrayPng(const std::string& path, const std::vector<std::uint16_t>& pixels, int width, int height, int zlib_level) {
  if (pixels.size() != static_cast<size_t>(width) * height) throw SimError(path + ": pixel count does not match the size");
  writePngMat(path, cv::Mat(height, width, CV_16UC1, const_cast<std::uint16_t*>(pixels.data())), zlib_level);
}

}  // namespace travsim::sim
