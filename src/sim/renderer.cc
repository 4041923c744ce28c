#include "sim/renderer.h"

#include "common/units.h"

#include <GL/osmesa.h>
#include <gdal_priv.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>

namespace travsim::sim {

CameraKind parseCameraKind(const std::string& name) {
  if (name == "chase") return CameraKind::Chase;
  if (name == "top") return CameraKind::Top;
  if (name == "side") return CameraKind::Side;
  if (name == "free") return CameraKind::Free;
  throw SimError("unknown camera '" + name + "' (valid: chase, top, side, free)");
}

struct Renderer::Impl {
  const World& world;
  ModelPtr model;  // its own copy: the buffer size and samples it sets must not touch the shared model
  int width, height;
  Quality quality;
  OSMesaContext gl = nullptr;
  std::vector<std::uint8_t> buffer;  // OSMesa's default framebuffer (RGBA)
  mjvScene scene;
  mjrContext context;
  mjvOption option;

  Impl(const World& w, int wd, int ht, Quality q) : world(w), model(copyModel(w)), width(wd), height(ht), quality(q) {}
};

Renderer::Renderer(const World& world, int width, int height, Quality quality)
    : impl_(std::make_unique<Impl>(world, width, height, quality)) {
  if (width < 16 || height < 16 || width > 4096 || height > 4096)
    throw SimError("image size " + std::to_string(width) + " x " + std::to_string(height) + " is outside 16..4096");
  Impl& r = *impl_;
  r.gl = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!r.gl) throw SimError("cannot create an OSMesa context (is libosmesa6 installed?)");
  r.buffer.assign(static_cast<size_t>(width) * height * 4, 0);
  if (!OSMesaMakeCurrent(r.gl, r.buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
    OSMesaDestroyContext(r.gl);
    throw SimError("cannot make the OSMesa context current");
  }
  mjModel* m = r.model.get();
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
  r.scene.flags[mjRND_SKYBOX] = 0;
}

Renderer::~Renderer() {
  if (!impl_) return;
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

void writePng(const std::string& path, const Image& image) {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
  std::error_code ec;
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDriver* png = GetGDALDriverManager()->GetDriverByName("PNG");
  if (!mem || !png) throw SimError("GDAL has no PNG driver");
  GDALDataset* ds = mem->Create("", image.width, image.height, 3, GDT_Byte, nullptr);
  for (int b = 0; b < 3; ++b)
    if (ds->GetRasterBand(b + 1)->RasterIO(GF_Write, 0, 0, image.width, image.height,
                                           const_cast<std::uint8_t*>(image.rgb.data()) + b, image.width,
                                           image.height, GDT_Byte, 3, 3 * image.width, nullptr) != CE_None) {
      GDALClose(ds);
      throw SimError(path + ": cannot fill the image");
    }
  CPLPushErrorHandler(CPLQuietErrorHandler);
  GDALDataset* out = png->CreateCopy(path.c_str(), ds, FALSE, nullptr, nullptr, nullptr);
  CPLPopErrorHandler();
  GDALClose(ds);
  if (!out) throw SimError(path + ": cannot write the PNG");
  GDALClose(out);
  std::filesystem::remove(path + ".aux.xml", ec);
}

}  // namespace travsim::sim
