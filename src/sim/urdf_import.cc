#include "sim/urdf_import.h"

#include "sim/controller.h"
#include "sim/drive.h"
#include "sim/envelope.h"
#include "sim/world.h"
#include "terrain/generators.h"

#include <Eigen/Geometry>
#include <assimp/Exporter.hpp>
#include <assimp/config.h>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <nlohmann/json.hpp>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace travsim::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

Isometry3d toIso(const urdf::Pose& p) {
  Isometry3d t = Isometry3d::Identity();
  t.translate(Vector3d(p.position.x, p.position.y, p.position.z));
  t.rotate(Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized());
  return t;
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(9);
  o << (std::abs(v) < 1e-12 ? 0.0 : v);
  return o.str();
}
std::string vec(const Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
std::string posQuat(const Isometry3d& t) {
  const Quaterniond q(t.rotation());
  return "pos=\"" + vec(t.translation()) + "\" quat=\"" + num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " +
         num(q.z()) + "\"";
}

// XML attribute values from URDF names: no quotes or angle brackets.
std::string safeName(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ? c : '_';
  return out.empty() ? "unnamed" : out;
}

struct ConvertedMesh {
  std::string name, file;          ///< MJCF mesh name; path relative to the model directory
  std::vector<Vector3d> vertices;  ///< mesh frame, unscaled
};

class Importer {
 public:
  Importer(std::string urdf_path, std::string out_dir, UrdfImportOptions options)
      : urdf_path_(std::move(urdf_path)), out_dir_(std::move(out_dir)), opt_(std::move(options)) {}

  UrdfImportReport run() {
    checkNotXacro();
    model_ = urdf::parseURDFFile(urdf_path_);
    if (!model_) throw UrdfImportError(urdf_path_ + ": not a valid URDF (urdfdom could not parse it; its message is above)");
    urdf::LinkConstSharedPtr root = model_->getRoot();
    if (!root) throw UrdfImportError(urdf_path_ + ": the URDF has no root link");
    // A "world" root welded to the robot is the fixed-base convention; travsim robots are free.
    if (root->name == "world" && root->child_joints.size() == 1) root = model_->getLink(root->child_joints[0]->child_link_name);
    root_name_ = root->name;
    report_.name = safeName(opt_.name.empty() ? model_->getName() : opt_.name);
    fs::create_directories(fs::path(out_dir_) / "meshes");
    checkJoints(root);

    std::ostringstream body;
    emitLink(root, Isometry3d::Identity(), body, 2, true);
    chooseWheels(root);
    writeMjcf(body.str());
    writeSidecar();
    report_.model_dir = fs::absolute(out_dir_).lexically_normal().string();
    return report_;
  }

 private:
  void checkNotXacro() const {
    std::ifstream in(urdf_path_);
    if (!in) throw UrdfImportError(urdf_path_ + ": no such file");
    std::stringstream s;
    s << in.rdbuf();
    // Decided outside comments: expanded URDFs often keep commented-out macro calls.
    std::string text = s.str();
    for (size_t open; (open = text.find("<!--")) != std::string::npos;) {
      const size_t close = text.find("-->", open + 4);
      text.erase(open, close == std::string::npos ? std::string::npos : close + 3 - open);
    }
    if (fs::path(urdf_path_).extension() == ".xacro" || text.find("xmlns:xacro") != std::string::npos ||
        text.find("<xacro:") != std::string::npos)
      throw UrdfImportError(urdf_path_ + ": this is a xacro file; expand it first: xacro " + urdf_path_ + " > robot.urdf");
  }

  void checkJoints(const urdf::LinkConstSharedPtr& link) {
    ++report_.links;
    for (const auto& j : link->child_joints) {
      ++report_.joints;
      if (j->type == urdf::Joint::FLOATING || j->type == urdf::Joint::PLANAR || j->type == urdf::Joint::UNKNOWN)
        throw UrdfImportError(urdf_path_ + ": joint '" + j->name + "' is " +
                              (j->type == urdf::Joint::FLOATING ? "floating" : j->type == urdf::Joint::PLANAR ? "planar" : "of unknown type") +
                              "; supported: revolute, continuous, prismatic, fixed");
      checkJoints(model_->getLink(j->child_link_name));
    }
  }

  std::string resolveMesh(const std::string& uri, const std::string& link) const {
    fs::path p;
    const std::string pkg = "package://", file = "file://";
    if (uri.rfind(pkg, 0) == 0) {
      const std::string rest = uri.substr(pkg.size());
      const auto slash = rest.find('/');
      const std::string name = rest.substr(0, slash), rel = slash == std::string::npos ? "" : rest.substr(slash + 1);
      if (const auto it = opt_.package_roots.find(name); it != opt_.package_roots.end()) {
        p = fs::path(it->second) / rel;
      } else {
        // Without --package-root: a folder of that name above the URDF (the usual pkg/urdf/robot.urdf).
        for (fs::path d = fs::absolute(urdf_path_).parent_path(); !d.empty() && d != d.root_path(); d = d.parent_path())
          if (d.filename() == name) {
            p = d / rel;
            break;
          }
        if (p.empty())
          throw UrdfImportError(urdf_path_ + ": link '" + link + "' uses " + uri + " but package '" + name +
                                "' is unknown; pass --package-root " + name + "=DIR");
      }
    } else if (uri.rfind(file, 0) == 0) {
      p = uri.substr(file.size());
    } else {
      p = fs::path(uri).is_absolute() ? fs::path(uri) : fs::absolute(urdf_path_).parent_path() / uri;
    }
    if (!fs::exists(p)) throw UrdfImportError(urdf_path_ + ": link '" + link + "': mesh " + uri + " not found (looked at " + p.string() + ")");
    return p.string();
  }

  // Every mesh becomes a binary STL named after its link and role: unique by construction.
  const ConvertedMesh& convert(const std::string& uri, const std::string& link, const std::string& role) {
    const std::string source = resolveMesh(uri, link);
    const std::string key = source + "|" + role + link;
    if (const auto it = meshes_.find(key); it != meshes_.end()) return it->second;
    Assimp::Importer importer;
    // ROS meshes are in the robot's frame: no Y-up conversion of COLLADA files (units still apply).
    importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
    // Only triangles may reach the STL: COLLADA files carry <lines> (and points) beside their
    // triangles, which assimp's STL writer counts in the header but does not write.
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    const aiScene* scene = importer.ReadFile(source, aiProcess_Triangulate | aiProcess_SortByPType |
                                                         aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices);
    const std::string why = importer.GetErrorString();
    if (!scene && why.find("No meshes remaining") == std::string::npos)
      throw UrdfImportError(urdf_path_ + ": link '" + link + "': cannot read mesh " + source + " (" + why + ")");
    if (!scene || scene->mNumMeshes == 0)
      throw UrdfImportError(urdf_path_ + ": link '" + link + "': mesh " + source + " has no triangles (only lines or points)");
    unsigned triangles = 0;
    for (unsigned i = 0; i < scene->mNumMeshes; ++i)
      for (unsigned f = 0; f < scene->mMeshes[i]->mNumFaces; ++f)
        if (scene->mMeshes[i]->mFaces[f].mNumIndices == 3) ++triangles;
    if (triangles == 0)
      throw UrdfImportError(urdf_path_ + ": link '" + link + "': mesh " + source + " has no triangles (only lines or points)");
    ConvertedMesh m;
    m.name = safeName(link) + "_" + role + std::to_string(meshes_.size());
    m.file = "meshes/" + m.name + ".stl";
    for (unsigned i = 0; i < scene->mNumMeshes; ++i)
      for (unsigned v = 0; v < scene->mMeshes[i]->mNumVertices; ++v) {
        const aiVector3D& p = scene->mMeshes[i]->mVertices[v];
        m.vertices.emplace_back(p.x, p.y, p.z);
      }
    Assimp::Exporter exporter;
    const fs::path stl = fs::path(out_dir_) / m.file;
    if (exporter.Export(scene, "stlb", stl.string()) != AI_SUCCESS)
      throw std::runtime_error(out_dir_ + ": cannot write " + m.file + " (" + exporter.GetErrorString() + ")");
    // Binary STL: 84-byte header and count, 50 bytes a triangle. Anything else is the importer's
    // defect (exit 1), named by mesh, not the user's input.
    const std::uintmax_t expected = 84 + 50ull * triangles;
    if (fs::file_size(stl) != expected)
      throw std::runtime_error("import-urdf: " + m.file + " (from " + source + ") was written with " +
                               std::to_string(fs::file_size(stl)) + " bytes, a binary STL of " + std::to_string(triangles) +
                               " triangles has " + std::to_string(expected) + ": an importer defect, please report it");
    ++report_.meshes;
    const ConvertedMesh& stored = meshes_.emplace(key, std::move(m)).first->second;
    if (role == "c") collision_mesh_.emplace(link, &stored);
    return stored;
  }

  // A geom for one URDF visual/collision element. Visual geoms touch nothing and weigh nothing.
  void emitGeometry(std::ostream& xml, int indent, const std::string& link, const urdf::GeometrySharedPtr& g,
                    const urdf::Pose& origin, bool collision, const std::string& rgba) {
    const std::string pad(indent * 2, ' ');
    const std::string cls = collision ? "class=\"collision\"" : "class=\"visual\"";
    const std::string where = posQuat(toIso(origin));
    switch (g->type) {
      case urdf::Geometry::SPHERE:
        xml << pad << "<geom " << cls << " type=\"sphere\" size=\"" << num(static_cast<urdf::Sphere&>(*g).radius) << "\" " << where << rgba << "/>\n";
        break;
      case urdf::Geometry::BOX: {
        const auto& d = static_cast<urdf::Box&>(*g).dim;
        xml << pad << "<geom " << cls << " type=\"box\" size=\"" << vec(0.5 * Vector3d(d.x, d.y, d.z)) << "\" " << where << rgba << "/>\n";
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<urdf::Cylinder&>(*g);
        xml << pad << "<geom " << cls << " type=\"cylinder\" size=\"" << num(c.radius) << " " << num(0.5 * c.length) << "\" " << where << rgba << "/>\n";
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& mesh = static_cast<urdf::Mesh&>(*g);
        const ConvertedMesh& m = convert(mesh.filename, link, collision ? "c" : "v");
        mesh_assets_[m.name] = "<mesh name=\"" + m.name + "\" file=\"" + m.file + "\" scale=\"" +
                               vec(Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z)) + "\"/>";
        xml << pad << "<geom " << cls << " type=\"mesh\" mesh=\"" << m.name << "\" " << where << rgba << "/>\n";
        break;
      }
    }
  }

  void emitLink(const urdf::LinkConstSharedPtr& link, const Isometry3d& base_T_link, std::ostream& xml, int indent, bool root) {
    const std::string pad(indent * 2, ' ');
    link_pose_[link->name] = base_T_link;
    if (root) xml << pad << "<freejoint name=\"root\"/>\n";
    if (link->inertial && link->inertial->mass > 0) {
      const auto& in = *link->inertial;
      report_.mass_kg += in.mass;
      // MJCF takes fullinertia in the body frame (no quat with it): rotate the URDF tensor there.
      const Isometry3d t = toIso(in.origin);
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      I = t.rotation() * I * t.rotation().transpose();
      xml << pad << "<inertial pos=\"" << vec(t.translation()) << "\" mass=\"" << num(in.mass) << "\" fullinertia=\""
          << num(I(0, 0)) << " " << num(I(1, 1)) << " " << num(I(2, 2)) << " " << num(I(0, 1)) << " " << num(I(0, 2)) << " "
          << num(I(1, 2)) << "\"/>\n";
    } else {
      // URDF: no <inertial>, no mass. The compiler's boundmass/boundinertia (writeMjcf) give it the
      // 1 g MuJoCo needs on a moving body; geoms add nothing (inertiafromgeom="false").
      report_.notes.push_back("link '" + link->name + "' has no inertial: massless, as in the URDF (MuJoCo's bound: 1 g)");
    }
    for (const auto& c : link->collision_array)
      if (c && c->geometry) emitGeometry(xml, indent, link->name, c->geometry, c->origin, true, "");
    for (const auto& v : link->visual_array) {
      if (!v || !v->geometry) continue;
      std::string rgba;
      if (v->material)
        rgba = " rgba=\"" + num(v->material->color.r) + " " + num(v->material->color.g) + " " + num(v->material->color.b) + " " +
               num(v->material->color.a) + "\"";
      emitGeometry(xml, indent, link->name, v->geometry, v->origin, false, rgba);
    }
    for (const auto& j : link->child_joints) {
      const urdf::LinkConstSharedPtr child = model_->getLink(j->child_link_name);
      const Isometry3d t = toIso(j->parent_to_joint_origin_transform);
      xml << pad << "<body name=\"" << safeName(child->name) << "\" " << posQuat(t) << ">\n";
      const std::string jpad = pad + "  ";
      const Vector3d axis(j->axis.x, j->axis.y, j->axis.z);
      const std::string damping = j->dynamics ? " damping=\"" + num(j->dynamics->damping) + "\" frictionloss=\"" + num(j->dynamics->friction) + "\"" : "";
      if (j->type == urdf::Joint::CONTINUOUS) {
        xml << jpad << "<joint name=\"" << safeName(j->name) << "\" type=\"hinge\" axis=\"" << vec(axis) << "\"" << damping << "/>\n";
        continuous_.push_back(j);
      } else if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::PRISMATIC) {
        const bool hinge = j->type == urdf::Joint::REVOLUTE;
        xml << jpad << "<joint name=\"" << safeName(j->name) << "\" type=\"" << (hinge ? "hinge" : "slide") << "\" axis=\"" << vec(axis) << "\"";
        if (j->limits && j->limits->upper > j->limits->lower)
          xml << " range=\"" << num(j->limits->lower) << " " << num(j->limits->upper) << "\"";
        xml << damping << "/>\n";
        held_.push_back(j);
      }
      emitLink(child, base_T_link * t, xml, indent + 1, false);
      xml << pad << "</body>\n";
    }
  }

  // Radius of a continuous joint's child link if it is round about the joint axis, else 0.
  double wheelRadius(const urdf::JointConstSharedPtr& j) const {
    const urdf::LinkConstSharedPtr link = model_->getLink(j->child_link_name);
    Vector3d axis(j->axis.x, j->axis.y, j->axis.z);
    if (axis.norm() < 1e-9) return 0;
    axis.normalize();
    const auto& elems = link->collision_array;
    for (const auto& c : elems) {
      if (!c || !c->geometry) continue;
      const Isometry3d t = toIso(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::SPHERE: return static_cast<urdf::Sphere&>(*c->geometry).radius;
        case urdf::Geometry::CYLINDER: {
          const Vector3d cyl_axis = t.rotation() * Vector3d::UnitZ();
          if (std::abs(cyl_axis.dot(axis)) > 0.95) return static_cast<urdf::Cylinder&>(*c->geometry).radius;
          break;
        }
        case urdf::Geometry::MESH: {
          const auto& mesh = static_cast<urdf::Mesh&>(*c->geometry);
          const auto it = collision_mesh_.find(j->child_link_name);
          if (it == collision_mesh_.end()) break;
          // Extents along the axis and two directions across it: round means the two across agree.
          const Vector3d u = axis.unitOrthogonal(), w = axis.cross(u);
          double lo[3] = {1e18, 1e18, 1e18}, hi[3] = {-1e18, -1e18, -1e18};
          for (const Vector3d& v0 : it->second->vertices) {
            const Vector3d p = t * Vector3d(v0.x() * mesh.scale.x, v0.y() * mesh.scale.y, v0.z() * mesh.scale.z);
            const double proj[3] = {p.dot(axis), p.dot(u), p.dot(w)};
            for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], proj[k]), hi[k] = std::max(hi[k], proj[k]);
          }
          const double ea = hi[0] - lo[0], eu = hi[1] - lo[1], ew = hi[2] - lo[2];
          if (std::abs(eu - ew) <= 0.1 * std::max(eu, ew) && ea < std::max(eu, ew)) return 0.25 * (eu + ew);
          break;
        }
        default: break;
      }
    }
    return 0;
  }

  void chooseWheels(const urdf::LinkConstSharedPtr& root) {
    for (const auto& j : continuous_) {
      const double r = wheelRadius(j);
      if (r <= 0) {
        report_.notes.push_back("continuous joint '" + j->name + "' is not a wheel (its link is not round about the axis): left passive");
        continue;
      }
      const Isometry3d& pose = link_pose_.at(j->child_link_name);
      ImportedWheel w;
      w.joint = safeName(j->name);
      w.radius_m = r;
      w.x_m = pose.translation().x(), w.y_m = pose.translation().y(), w.z_m = pose.translation().z();
      w.left = w.y_m > 0;
      if (j->limits) w.effort_limit_nm = std::max(0.0, j->limits->effort), w.velocity_limit_radps = std::max(0.0, j->limits->velocity);
      const Vector3d axis_base = pose.rotation() * Vector3d(j->axis.x, j->axis.y, j->axis.z);
      wheel_forward_sign_[w.joint] = axis_base.y() >= 0 ? 1 : -1;  // +spin rolls forward when the axis points left
      report_.wheels.push_back(w);
    }
    if (report_.wheels.empty()) {
      std::string found;
      std::function<void(const urdf::LinkConstSharedPtr&)> list = [&](const urdf::LinkConstSharedPtr& l) {
        for (const auto& j : l->child_joints) {
          static const char* names[] = {"unknown", "revolute", "continuous", "prismatic", "floating", "planar", "fixed"};
          found += (found.empty() ? "" : ", ") + j->name + " (" + names[std::clamp(static_cast<int>(j->type), 0, 6)] + ")";
          list(model_->getLink(j->child_link_name));
        }
      };
      list(root);
      throw UrdfImportError(urdf_path_ + ": no wheels: travsim drives continuous joints whose child link is a cylinder, a "
                            "sphere or a round mesh about the joint axis; found " + std::to_string(report_.joints) +
                            " joints: " + (found.empty() ? "none" : found));
    }
    const bool has_left = std::any_of(report_.wheels.begin(), report_.wheels.end(), [](const auto& w) { return w.left; });
    const bool has_right = std::any_of(report_.wheels.begin(), report_.wheels.end(), [](const auto& w) { return !w.left; });
    if (!has_left || !has_right)
      throw UrdfImportError(urdf_path_ + ": wheels found only on one side (y " + std::string(has_left ? "> 0" : "< 0") +
                            "); skid or differential drive needs wheels left and right");
    for (bool left : {true, false}) {
      ImportedWheel* biggest = nullptr;
      for (ImportedWheel& w : report_.wheels)
        if (w.left == left) {
          if (opt_.drive == DriveKind::Skid) w.driven = true;
          if (!biggest || w.radius_m > biggest->radius_m) biggest = &w;
        }
      biggest->driven = true;
    }
  }

  std::vector<const ImportedWheel*> driven() const {
    std::vector<const ImportedWheel*> out;
    for (const auto& w : report_.wheels)
      if (w.driven) out.push_back(&w);
    return out;
  }
  double wheelRadiusMean() const {
    double s = 0;
    for (const auto* w : driven()) s += w->radius_m;
    return s / driven().size();
  }

  void writeMjcf(const std::string& body) {
    const double mass = std::max(report_.mass_kg, 0.1);
    const auto wheels = driven();
    const double r = wheelRadiusMean();
    const double n = static_cast<double>(wheels.size());
    // Gains scaled to the robot (the Summit-XL's hand-tuned servos follow the same rule): a velocity
    // servo stiff enough to hold the commanded speed. Torque and speed: the URDF's <limit effort
    // velocity> where every driven wheel has one; otherwise twice the traction limit (mu m g r shared
    // by the driven wheels, mu = 1: the wheels can always slip) and 1.5 x the nominal speed.
    const double kv = std::max(0.05, 120.0 * mass * r * r / n);
    double urdf_effort = 1e300, urdf_velocity = 1e300;
    for (const auto* w : wheels)
      urdf_effort = std::min(urdf_effort, w->effort_limit_nm), urdf_velocity = std::min(urdf_velocity, w->velocity_limit_radps);
    const bool effort_from_urdf = urdf_effort > 0 && urdf_effort < 1e300;
    const bool velocity_from_urdf = urdf_velocity > 0 && urdf_velocity < 1e300;
    const double torque = effort_from_urdf ? urdf_effort : std::max(0.1, 2.0 * mass * 9.81 * r / n);
    max_wheel_speed_ = velocity_from_urdf ? urdf_velocity : 1.5 * opt_.nominal_speed_mps / r;
    torque_source_ = effort_from_urdf ? "the URDF's effort limit" : "2 x the traction limit mu m g r / wheels, mu 1";
    speed_source_ = velocity_from_urdf ? "the URDF's velocity limit" : "1.5 x --speed-mps / r";
    std::ofstream out(fs::path(out_dir_) / (report_.name + ".xml"));
    out << "<!-- Imported from " << fs::path(urdf_path_).filename().string() << " by travsim import-urdf. Edit freely:\n"
        << "     robot.json says which actuators drive which side. Robot geoms touch the terrain only\n"
        << "     (contype 2, conaffinity 1); visual geoms touch nothing and weigh nothing. -->\n"
        << "<mujoco model=\"" << report_.name << "\">\n"
        << "  <!-- Masses and inertias are the URDF's <inertial> only (inertiafromgeom false: a link without one\n"
        << "       is massless, as URDF says); boundmass/boundinertia lift a massless moving body to the\n"
        << "       1 g / 1e-6 kg m^2 MuJoCo needs. -->\n"
        << "  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\" boundmass=\"0.001\" boundinertia=\"1e-6\"/>\n"
        << "  <option timestep=\"0.002\" integrator=\"implicit\"/>\n"
        << "  <default>\n"
        << "    <default class=\"collision\"><geom contype=\"2\" conaffinity=\"1\" condim=\"3\" friction=\"1.0 0.005 0.0001\" group=\"0\"/></default>\n"
        << "    <default class=\"visual\"><geom contype=\"0\" conaffinity=\"0\" mass=\"0\" group=\"1\"/></default>\n"
        << "  </default>\n";
    if (!mesh_assets_.empty()) {
      out << "  <asset>\n";
      for (const auto& [_, line] : mesh_assets_) out << "    " << line << "\n";
      out << "  </asset>\n";
    }
    out << "  <worldbody>\n    <body name=\"" << safeName(root_name_) << "\">\n"
        << body << "    </body>\n  </worldbody>\n  <actuator>\n";
    for (const auto* w : wheels)
      out << "    <velocity name=\"drive_" << w->joint << "\" joint=\"" << w->joint << "\" gear=\"" << wheel_forward_sign_.at(w->joint)
          << "\" kv=\"" << num(kv) << "\" ctrlrange=\"" << num(-max_wheel_speed_) << " " << num(max_wheel_speed_)
          << "\" forcelimited=\"true\" forcerange=\"" << num(-torque) << " " << num(torque) << "\"/>\n";
    for (const auto& j : held_) {
      const double effort = j->limits && j->limits->effort > 0 ? j->limits->effort : 10.0;
      out << "    <position name=\"hold_" << safeName(j->name) << "\" joint=\"" << safeName(j->name) << "\" kp=\""
          << num(std::max(1.0, 20.0 * effort)) << "\" forcelimited=\"true\" forcerange=\"" << num(-effort) << " " << num(effort) << "\"/>\n";
      report_.notes.push_back("joint '" + j->name + "' is held at 0 by a position servo (effort limit " + num(effort) + ")");
    }
    out << "  </actuator>\n</mujoco>\n";
    if (!out) throw RobotError(out_dir_ + ": cannot write " + report_.name + ".xml");
    report_.notes.push_back("wheel servos: kv " + num(kv) + " N m s/rad, torque limit " + num(torque) + " N m (" + torque_source_ +
                            "), speed limit " + num(max_wheel_speed_) + " rad/s (" + speed_source_ + ")");
  }

  // Footprint and resting height from the compiled model's collision geoms at qpos0.
  void writeSidecar() {
    const std::string mjcf = (fs::path(out_dir_) / (report_.name + ".xml")).string();
    installMujocoHandlers();
    char error[1024] = "";
    ModelPtr m(mj_loadXML(mjcf.c_str(), nullptr, error, sizeof error));
    if (!m) throw std::runtime_error("import-urdf: the MJCF it generated from " + urdf_path_ + " does not compile (an importer defect): " + error);
    DataPtr d(mj_makeData(m.get()));
    mj_forward(m.get(), d.get());
    Vector3d lo = Vector3d::Constant(1e18), hi = Vector3d::Constant(-1e18);
    for (int g = 0; g < m->ngeom; ++g) {
      if (m->geom_contype[g] == 0) continue;
      const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(d->geom_xmat + 9 * g);
      const Vector3d c(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
      const mjtNum* s = m->geom_size + 3 * g;
      Vector3d half;
      switch (m->geom_type[g]) {
        case mjGEOM_SPHERE: half = Vector3d::Constant(s[0]); break;
        case mjGEOM_BOX: half = R.cwiseAbs() * Vector3d(s[0], s[1], s[2]); break;
        case mjGEOM_CYLINDER:
        case mjGEOM_CAPSULE:
          for (int k = 0; k < 3; ++k)
            half[k] = std::abs(R(k, 2)) * s[1] + s[0] * std::sqrt(std::max(0.0, 1 - R(k, 2) * R(k, 2))) +
                      (m->geom_type[g] == mjGEOM_CAPSULE ? s[0] * std::abs(R(k, 2)) : 0.0);
          break;
        case mjGEOM_MESH: {
          const int id = m->geom_dataid[g];
          for (int v = 0; v < m->mesh_vertnum[id]; ++v) {
            const float* p = m->mesh_vert + 3 * (m->mesh_vertadr[id] + v);
            const Vector3d w = c + R * Vector3d(p[0], p[1], p[2]);
            lo = lo.cwiseMin(w), hi = hi.cwiseMax(w);
          }
          continue;
        }
        default: half = Vector3d::Constant(m->geom_rbound[g]);
      }
      lo = lo.cwiseMin(c - half), hi = hi.cwiseMax(c + half);
    }
    report_.mass_kg = mj_getTotalmass(m.get());
    double left_y = 0, right_y = 0;
    int nl = 0, nr = 0;
    nlohmann::json left = nlohmann::json::array(), right = nlohmann::json::array();
    for (const auto* w : driven()) {
      (w->left ? left : right).push_back("drive_" + w->joint);
      (w->left ? left_y : right_y) += w->y_m;
      ++(w->left ? nl : nr);
    }
    const double track = left_y / nl - right_y / nr;
    nlohmann::json j{
        {"name", report_.name},
        {"description", "imported from " + fs::path(urdf_path_).filename().string() + " by travsim import-urdf"},
        {"mjcf", report_.name + ".xml"},
        {"locomotion", "skid_steer"},
        {"mass_kg", std::round(report_.mass_kg * 1000) / 1000},
        {"timestep_s", 0.002},
        {"nominal_speed_mps", opt_.nominal_speed_mps},
        {"max_yaw_rate_radps", std::max(0.2, 2 * opt_.nominal_speed_mps / track)},
        {"footprint_m", {hi.x() - lo.x(), hi.y() - lo.y()}},
        {"spawn_height_m", std::max(0.0, -lo.z())},
        {"limits", {{"tip_roll_rad", 0.9}, {"tip_pitch_rad", 0.9}}},
        {"drive", {{"wheel_radius_m", wheelRadiusMean()}, {"track_width_m", track}, {"max_wheel_speed_radps", max_wheel_speed_},
                   {"left_actuators", left}, {"right_actuators", right}}},
        {"controller", {{"heading_kp", 2.0}, {"skid_factor", opt_.drive == DriveKind::Skid ? 1.5 : 1.0}, {"slowdown_radius_m", 0.3}}}};
    std::ofstream out(fs::path(out_dir_) / "robot.json");
    out << j.dump(2) << "\n";
    if (!out) throw RobotError(out_dir_ + ": cannot write robot.json");
  }

  std::string urdf_path_, out_dir_;
  UrdfImportOptions opt_;
  urdf::ModelInterfaceSharedPtr model_;
  UrdfImportReport report_;
  std::map<std::string, ConvertedMesh> meshes_;
  std::map<std::string, const ConvertedMesh*> collision_mesh_;  ///< link -> its first collision mesh
  std::string root_name_;
  std::map<std::string, std::string> mesh_assets_;
  std::map<std::string, Isometry3d, std::less<>, Eigen::aligned_allocator<std::pair<const std::string, Isometry3d>>> link_pose_;
  std::vector<urdf::JointConstSharedPtr> continuous_, held_;
  std::map<std::string, int> wheel_forward_sign_;
  double max_wheel_speed_ = 0;
  std::string torque_source_, speed_source_;
};

}  // namespace

UrdfImportReport importUrdf(const std::string& urdf_path, const std::string& out_dir, const UrdfImportOptions& options) {
  // A failed import leaves no half-written model folder behind (one that was there is left alone).
  const bool created_here = !fs::exists(out_dir);
  try {
    return Importer(urdf_path, out_dir, options).run();
  } catch (...) {
    std::error_code ec;
    if (created_here) fs::remove_all(out_dir, ec);
    throw;
  }
}

ImportCheck checkImportedRobot(const std::string& model_dir) {
  const RobotSpec robot = loadRobot(model_dir);
  terrain::GeneratorParams p;
  p.kind = terrain::TerrainKind::Flat;
  p.size_x_m = 6, p.size_y_m = 4, p.resolution_m = 0.05;
  const World w = buildWorld(terrain::generateTerrain(p), robot);
  DataPtr d = makeData(w);
  auto controller = makeController(w);
  placeRobot(w, d.get(), 2.0, 2.0, 0.0);
  ImportCheck c;
  c.settled = settle(w, d.get(), *controller, 3.0, &c.settle_s);
  c.base_height_m = baseState(w, d.get()).z;
  if (!c.settled) {
    c.detail = "MuJoCo became unstable while the robot settled";
    return c;
  }
  DriveSpec spec;
  spec.goal_x_m = 3.0, spec.goal_y_m = 2.0;
  spec.time_limit_s = 3.0 / robot.nominal_speed_mps + 2.0;
  const DriveResult r = driveToGoal(w, d.get(), *controller, spec);
  c.drove = r.outcome == Outcome::Success;
  c.distance_m = r.end.x - 2.0;
  c.time_s = r.time_s;
  c.detail = std::string(outcomeName(r.outcome)) + (r.detail.empty() ? "" : ": " + r.detail);
  measureFlat(robot, &c.flat_speed_mps, &c.turn_rate_radps);
  const ProbeResult ramp = runProbe(robot, ProbeFamily::Ramp, 10.0);
  c.ramp10_passed = ramp.drive.outcome == Outcome::Success;
  c.ramp10_detail = std::string(outcomeName(ramp.drive.outcome)) + (ramp.drive.detail.empty() ? "" : ": " + ramp.drive.detail);
  return c;
}

}  // namespace travsim::sim
