#include "palm/foxglove/scene.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "palm/common/json.h"
#include "palm/hand/descriptor.h"
#include "palm/sim/linkage.h"

namespace palm::foxglove {
namespace {

constexpr int kOutlinePoints = 64;
constexpr double kMetresPerNewton = 0.01;  // contact force arrows

void Vec3(core::JsonWriter& j, const char* key, double x, double y, double z = 0.0) {
  j.Key(key).BeginObject().Field("x", x).Field("y", y).Field("z", z).EndObject();
}
void Pose(core::JsonWriter& j, double x, double y, double theta) {
  j.Key("pose").BeginObject();
  Vec3(j, "position", x, y);
  j.Key("orientation").BeginObject().Field("x", 0.0).Field("y", 0.0);
  j.Field("z", std::sin(theta / 2)).Field("w", std::cos(theta / 2)).EndObject();
  j.EndObject();
}
void Color(core::JsonWriter& j, double r, double g, double b, double a = 1.0) {
  j.Key("color").BeginObject().Field("r", r).Field("g", g).Field("b", b).Field("a", a).EndObject();
}
void Time(core::JsonWriter& j, const char* key, std::int64_t ns) {
  const std::int64_t sec = ns >= 0 ? ns / 1000000000 : 0;
  j.Key(key)
      .BeginObject()
      .Field("sec", sec)
      .Field("nsec", ns >= 0 ? ns % 1000000000 : 0)
      .EndObject();
}
void Meta(core::JsonWriter& j, const char* key, const std::string& value) {
  j.BeginObject().Field("key", key).Field("value", value).EndObject();
}
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
// A line primitive: 0 line strip, 1 line loop.
template <class Points>
void Line(core::JsonWriter& j, int type, double thickness, const Points& points, double r, double g,
          double b) {
  j.BeginObject().Field("type", type);
  Pose(j, 0, 0, 0);
  j.Field("thickness", thickness).Field("scale_invariant", false);
  j.Key("points").BeginArray();
  for (const auto& p : points) {
    j.BeginObject().Field("x", p.x()).Field("y", p.y()).Field("z", 0.0).EndObject();
  }
  j.EndArray();
  Color(j, r, g, b);
  j.Key("colors").BeginArray().EndArray().Key("indices").BeginArray().EndArray();
  j.EndObject();
}
void Sphere(core::JsonWriter& j, double x, double y, double diameter, double r, double g,
            double b) {
  j.BeginObject();
  Pose(j, x, y, 0);
  Vec3(j, "size", diameter, diameter, diameter);
  Color(j, r, g, b);
  j.EndObject();
}
// An entity's opening: timestamp, frame, id, no lifetime; the caller writes its primitives.
void BeginEntity(core::JsonWriter& j, const std::string& id, std::int64_t stamp_ns) {
  j.BeginObject();
  Time(j, "timestamp", stamp_ns);
  j.Field("frame_id", "palm").Field("id", id);
  Time(j, "lifetime", 0);
  j.Field("frame_locked", false);
}
void EmptyArrays(core::JsonWriter& j, std::initializer_list<const char*> keys) {
  for (const char* k : keys) j.Key(k).BeginArray().EndArray();
}

}  // namespace

struct HandScene::Finger {
  msg::FingerDescriptor d;
  std::unique_ptr<sim::Linkage> linkage;  // null: the descriptor's linkage is not valid
  Eigen::Vector2d base{0, 0};
  double base_angle = 0;
};

HandScene::HandScene(const sim::ShapeConfig& object_shape)
    : shape_(sim::ObjectShape::FromConfig(object_shape)) {}
HandScene::~HandScene() = default;

bool HandScene::OnDescriptor(const msg::FingerDescriptor& d) {
  auto& f = fingers_[d.finger_id];
  if (f && f->d == d) return f->linkage != nullptr;
  f = std::make_unique<Finger>();
  f->d = d;
  try {
    hand::ValidateDescriptor(d);
    const sim::FingerConfig c = hand::ToFingerConfig(d);
    f->linkage = std::make_unique<sim::Linkage>(c.linkage);
    f->base = c.base_position;
    f->base_angle = c.base_angle;
  } catch (const std::exception&) {
    f->linkage.reset();
  }
  return f->linkage != nullptr;
}

void HandScene::OnFingerGone(std::uint32_t id) {
  if (fingers_.erase(id) + joints_.erase(id) + modes_.erase(id) > 0) gone_.push_back(id);
}

std::string HandScene::Update(std::int64_t stamp_ns) {
  core::JsonWriter j;
  j.BeginObject().Key("deletions").BeginArray();
  for (std::uint32_t id : gone_) {
    j.BeginObject();
    Time(j, "timestamp", stamp_ns);
    j.Field("type", 0).Field("id", "finger/" + std::to_string(id)).EndObject();  // 0: matching id
  }
  gone_.clear();
  j.EndArray().Key("entities").BeginArray();
  if (has_object_) {
    BeginEntity(j, "object", stamp_ns);
    j.Key("metadata").BeginArray();
    Meta(j, "step", std::to_string(object_.step));
    Meta(j, "x", Num(object_.x));
    Meta(j, "y", Num(object_.y));
    Meta(j, "theta", Num(object_.theta));
    j.EndArray();
    EmptyArrays(j, {"arrows", "cubes"});
    j.Key("spheres").BeginArray();
    Sphere(j, object_.x, object_.y, 0.004, 0.9, 0.9, 0.9);
    j.EndArray();
    EmptyArrays(j, {"cylinders"});
    j.Key("lines").BeginArray();
    // The outline in the object's frame, placed by the object's pose.
    const Eigen::Rotation2Dd rot(object_.theta);
    const Eigen::Vector2d centre(object_.x, object_.y);
    std::vector<Eigen::Vector2d> outline;
    for (int k = 0; k < kOutlinePoints; ++k) {
      outline.push_back(centre + rot * shape_.Point(2.0 * std::numbers::pi * k / kOutlinePoints));
    }
    Line(j, 1, 0.002, outline, 0.95, 0.75, 0.2);
    j.EndArray();
    EmptyArrays(j, {"triangles", "texts", "models"});
    j.EndObject();
  }
  for (const auto& [id, f] : fingers_) {
    auto js = joints_.find(id);
    BeginEntity(j, "finger/" + std::to_string(id), stamp_ns);
    j.Key("metadata").BeginArray();
    if (js != joints_.end()) {
      Meta(j, "step", std::to_string(js->second.step));
      Meta(j, "in_contact", js->second.in_contact ? "true" : "false");
      Meta(j, "fx", Num(js->second.contact_force[0]));
      Meta(j, "fy", Num(js->second.contact_force[1]));
    }
    if (auto m = modes_.find(id); m != modes_.end()) {
      Meta(j, "mode", std::to_string(static_cast<std::uint32_t>(m->second)));
    }
    j.EndArray();
    j.Key("arrows").BeginArray();
    if (js != joints_.end() && js->second.in_contact) {
      const auto& s = js->second;
      const double fx = s.contact_force[0], fy = s.contact_force[1];
      const double n = std::hypot(fx, fy);
      if (n > 1e-9) {
        j.BeginObject();
        Pose(j, s.endpoint[0], s.endpoint[1], std::atan2(fy, fx));
        j.Field("shaft_length", kMetresPerNewton * n).Field("shaft_diameter", 0.002);
        j.Field("head_length", 0.004).Field("head_diameter", 0.004);
        Color(j, 0.9, 0.2, 0.2);
        j.EndObject();
      }
    }
    j.EndArray();
    EmptyArrays(j, {"cubes"});
    j.Key("spheres").BeginArray();
    if (js != joints_.end()) {
      Sphere(j, js->second.endpoint[0], js->second.endpoint[1], 2 * f->d.effector_radius, 0.3, 0.6,
             1.0);
    }
    j.EndArray();
    EmptyArrays(j, {"cylinders"});
    j.Key("lines").BeginArray();
    if (f->linkage && js != joints_.end()) {
      sim::LinkagePose pose;
      const Eigen::Vector2d q(js->second.position[0], js->second.position[1]);
      if (f->linkage->ForwardKinematics(q, &pose)) {
        const Eigen::Rotation2Dd rot(f->base_angle);
        const Eigen::Vector2d ground4(f->d.link_lengths[4], 0.0);
        std::vector<Eigen::Vector2d> strip;
        for (const Eigen::Vector2d& p :
             {Eigen::Vector2d(0, 0), pose.elbow1, pose.passive, pose.elbow4, ground4}) {
          strip.push_back(f->base + rot * p);
        }
        Line(j, 0, 0.003, strip, 0.6, 0.6, 0.65);
        Line(j, 0, 0.002,
             std::vector<Eigen::Vector2d>{f->base + rot * pose.passive,
                                          f->base + rot * pose.endpoint},
             0.6, 0.6, 0.65);
      }
    }
    std::vector<Eigen::Vector2d> workspace;
    const std::size_t n = std::min<std::size_t>(f->d.workspace_points, msg::kMaxWorkspacePoints);
    for (std::size_t k = 0; k < n; ++k)
      workspace.emplace_back(f->d.workspace_x[k], f->d.workspace_y[k]);
    if (!workspace.empty()) Line(j, 1, 0.001, workspace, 0.4, 0.8, 0.4);
    j.EndArray();
    EmptyArrays(j, {"triangles", "texts", "models"});
    j.EndObject();
  }
  j.EndArray().EndObject();
  return j.str();
}

const std::string& SceneUpdateJsonSchema() {
  // Written from Foxglove's published message schemas (SceneUpdate, SceneEntity and the primitives
  // palm uses), as JSON Schema.
  static const std::string schema = R"({
  "title": "foxglove.SceneUpdate",
  "description": "An update to the entities displayed in a 3D scene",
  "$defs": {
    "time": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
    "vector3": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}},
    "quaternion": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}},
    "pose": {"type": "object", "properties": {"position": {"$ref": "#/$defs/vector3"}, "orientation": {"$ref": "#/$defs/quaternion"}}},
    "color": {"type": "object", "properties": {"r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}},
    "arrow": {"type": "object", "properties": {"pose": {"$ref": "#/$defs/pose"}, "shaft_length": {"type": "number"}, "shaft_diameter": {"type": "number"}, "head_length": {"type": "number"}, "head_diameter": {"type": "number"}, "color": {"$ref": "#/$defs/color"}}},
    "sphere": {"type": "object", "properties": {"pose": {"$ref": "#/$defs/pose"}, "size": {"$ref": "#/$defs/vector3"}, "color": {"$ref": "#/$defs/color"}}},
    "line": {"type": "object", "properties": {"type": {"type": "integer", "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"}, "pose": {"$ref": "#/$defs/pose"}, "thickness": {"type": "number"}, "scale_invariant": {"type": "boolean"}, "points": {"type": "array", "items": {"$ref": "#/$defs/vector3"}}, "color": {"$ref": "#/$defs/color"}, "colors": {"type": "array", "items": {"$ref": "#/$defs/color"}}, "indices": {"type": "array", "items": {"type": "integer"}}}},
    "keyValue": {"type": "object", "properties": {"key": {"type": "string"}, "value": {"type": "string"}}},
    "entity": {"type": "object", "properties": {
      "timestamp": {"$ref": "#/$defs/time"}, "frame_id": {"type": "string"}, "id": {"type": "string"},
      "lifetime": {"$ref": "#/$defs/time"}, "frame_locked": {"type": "boolean"},
      "metadata": {"type": "array", "items": {"$ref": "#/$defs/keyValue"}},
      "arrows": {"type": "array", "items": {"$ref": "#/$defs/arrow"}},
      "cubes": {"type": "array", "items": {"type": "object"}},
      "spheres": {"type": "array", "items": {"$ref": "#/$defs/sphere"}},
      "cylinders": {"type": "array", "items": {"type": "object"}},
      "lines": {"type": "array", "items": {"$ref": "#/$defs/line"}},
      "triangles": {"type": "array", "items": {"type": "object"}},
      "texts": {"type": "array", "items": {"type": "object"}},
      "models": {"type": "array", "items": {"type": "object"}}}},
    "deletion": {"type": "object", "properties": {"timestamp": {"$ref": "#/$defs/time"}, "type": {"type": "integer", "description": "0 MATCHING_ID, 1 ALL"}, "id": {"type": "string"}}}
  },
  "type": "object",
  "properties": {
    "deletions": {"type": "array", "items": {"$ref": "#/$defs/deletion"}},
    "entities": {"type": "array", "items": {"$ref": "#/$defs/entity"}}
  }
})";
  return schema;
}

}  // namespace palm::foxglove
