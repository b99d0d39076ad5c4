#include "ngf/io/graspnet_scene.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string_view>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "file_util.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"
#include "ngf/io/image_io.h"
#include "ngf/io/npy.h"
#include "tinyxml2.h"

namespace ngf::io {
namespace {

namespace fs = std::filesystem;
using internal::Av;

constexpr double kPoseTolerance = 1e-5;
constexpr int kDefaultWidth = 1280;
constexpr int kDefaultHeight = 720;

std::string SceneDir(const std::string& root, int scene_id) {
  return absl::StrFormat("%s/scenes/scene_%04d", root, scene_id);
}

std::string ViewFile(const std::string& dir, const char* sub, int ann_id, const char* ext) {
  return absl::StrFormat("%s/%s/%04d.%s", dir, sub, ann_id, ext);
}

bool IsRegularFile(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

// ---------------------------------------------------------------------------
// Numbers as text (locale-independent).

void AppendDouble(double x, std::string* out) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof(buf), x, std::chars_format::general, 12);
  out->append(buf, r.ptr);
}

// Parses whitespace-separated doubles; false on any non-number token.
bool ParseDoubles(std::string_view text, std::vector<double>* out) {
  out->clear();
  size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i == text.size()) break;
    size_t j = i;
    while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j]))) ++j;
    const char* b = text.data() + i;
    const char* e = text.data() + j;
    if (*b == '+') ++b;
    double v;
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e || !std::isfinite(v)) return false;
    out->push_back(v);
    i = j;
  }
  return true;
}

bool ParseInt(std::string_view text, int64_t* v) {
  size_t b = 0, e = text.size();
  while (b < e && std::isspace(static_cast<unsigned char>(text[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(text[e - 1]))) --e;
  if (b < e && text[b] == '+') ++b;
  const auto r = std::from_chars(text.data() + b, text.data() + e, *v);
  return b < e && r.ec == std::errc() && r.ptr == text.data() + e;
}

// ---------------------------------------------------------------------------
// Annotation XML.

void AppendEscaped(const std::string& s, std::string* out) {
  for (char c : s) {
    switch (c) {
      case '&':
        out->append("&amp;");
        break;
      case '<':
        out->append("&lt;");
        break;
      case '>':
        out->append("&gt;");
        break;
      case '"':
        out->append("&quot;");
        break;
      default:
        out->push_back(c);
    }
  }
}

// Annotation XML is read with tinyxml2; what follows checks the GraspNet schema on its tree.
constexpr size_t kMaxAnnotationObjects = 1000;
constexpr double kMaxPositionM = 100;
constexpr double kQuaternionNormTolerance = 1e-3;  // the dataset prints 4 digits

template <typename... Args>
absl::Status XmlError(const std::string& what, const tinyxml2::XMLNode* at, const Args&... args) {
  return InvalidArgument(what, ": line ", at->GetLineNum(), ": ", args...);
}

// tinyxml2 runs without entity processing (its own turns an unknown "&bogus;" into "bbogus;");
// the text is decoded here: the five XML entities and character references; any other entity
// is an error.
absl::Status DecodeText(std::string_view raw, std::string* out) {
  static const std::pair<std::string_view, char> kNamed[] = {
      {"amp", '&'}, {"lt", '<'}, {"gt", '>'}, {"quot", '"'}, {"apos", '\''}};
  out->clear();
  for (size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] != '&') {
      out->push_back(raw[i]);
      continue;
    }
    const size_t semi = raw.find(';', i);
    if (semi == std::string_view::npos) return InvalidArgument("unterminated entity in text");
    const std::string_view ent = raw.substr(i + 1, semi - i - 1);
    i = semi;
    const auto named = std::find_if(std::begin(kNamed), std::end(kNamed),
                                    [&](const auto& n) { return n.first == ent; });
    if (named != std::end(kNamed)) {
      out->push_back(named->second);
      continue;
    }
    if (ent.size() < 2 || ent[0] != '#') {
      return InvalidArgument("unknown entity '&", EscapeForMessage(Av(ent)), ";'");
    }
    uint32_t cp = 0;
    const bool hex = ent[1] == 'x' || ent[1] == 'X';
    const char* b = ent.data() + (hex ? 2 : 1);
    const char* e = ent.data() + ent.size();
    const auto r = std::from_chars(b, e, cp, hex ? 16 : 10);
    if (r.ec != std::errc() || r.ptr != e || cp == 0 || cp > 0x10ffff ||
        (cp >= 0xd800 && cp <= 0xdfff)) {
      return InvalidArgument("bad character reference '&", EscapeForMessage(Av(ent)), ";'");
    }
    internal::AppendUtf8(cp, out);
  }
  return absl::OkStatus();
}

// An object's fields: child element name -> (text, element). Text-only children, no repeats.
using ObjectFields = std::map<std::string, std::pair<std::string, const tinyxml2::XMLElement*>>;

absl::StatusOr<ObjectFields> ReadObjectFields(const tinyxml2::XMLElement& obj, size_t index,
                                              const std::string& what) {
  ObjectFields fields;
  for (const tinyxml2::XMLElement* f = obj.FirstChildElement(); f != nullptr;
       f = f->NextSiblingElement()) {
    if (f->FirstChildElement() != nullptr) {
      return XmlError(what, f, "object ", index, ": element <", f->Name(), "> must hold text only");
    }
    const char* raw = f->GetText();
    std::string text;
    if (absl::Status st = DecodeText(raw ? raw : "", &text); !st.ok()) {
      return XmlError(what, f, "object ", index, ": field '", f->Name(), "': ", st.message());
    }
    auto [it, inserted] = fields.emplace(f->Name(), std::pair{std::move(text), f});
    if (!inserted) {
      return XmlError(what, f, "object ", index, ": duplicate field '", f->Name(), "'");
    }
  }
  return fields;
}

absl::StatusOr<GraspNetObjectPose> ParseObject(const tinyxml2::XMLElement& obj, size_t index,
                                               const std::string& what) {
  NGF_ASSIGN_OR_RETURN(ObjectFields fields, ReadObjectFields(obj, index, what));
  auto require = [&](const char* name) -> absl::StatusOr<ObjectFields::mapped_type> {
    const auto it = fields.find(name);
    if (it == fields.end()) {
      return XmlError(what, &obj, "object ", index, ": missing field '", name, "'");
    }
    return it->second;
  };
  GraspNetObjectPose out;
  NGF_ASSIGN_OR_RETURN(const auto id, require("obj_id"));
  int64_t v;
  if (!ParseInt(id.first, &v) || v < 0 || v > 1000000) {
    return XmlError(what, id.second, "object ", index,
                    ": field 'obj_id' must be a non-negative integer, found '",
                    EscapeForMessage(id.first), "'");
  }
  out.object_id = static_cast<int>(v);
  if (fields.count("obj_name")) out.name = fields["obj_name"].first;
  if (fields.count("obj_path")) out.path = fields["obj_path"].first;
  // A field of exactly `n` numbers, with its element for messages.
  auto numbers = [&](const char* name, size_t n, const char* layout)
      -> absl::StatusOr<std::pair<std::vector<double>, const tinyxml2::XMLElement*>> {
    NGF_ASSIGN_OR_RETURN(const auto field, require(name));
    std::vector<double> v;
    if (!ParseDoubles(field.first, &v) || v.size() != n) {
      return XmlError(what, field.second, "object ", index, ": field '", name, "' must hold ", n,
                      " numbers (", layout, "), found '", EscapeForMessage(field.first), "'");
    }
    return std::pair{std::move(v), field.second};
  };
  NGF_ASSIGN_OR_RETURN(const auto pos, numbers("pos_in_world", 3, "x y z"));
  const std::vector<double>& p = pos.first;
  for (double x : p) {
    if (std::abs(x) > kMaxPositionM) {
      return XmlError(what, pos.second, "object ", index, ": field 'pos_in_world' value ", x,
                      " m is beyond +-", kMaxPositionM, " m");
    }
  }
  NGF_ASSIGN_OR_RETURN(const auto ori, numbers("ori_in_world", 4, "w x y z"));
  const std::vector<double>& q = ori.first;
  const Quatd quat(q[0], q[1], q[2], q[3]);
  if (!(std::abs(quat.norm() - 1) <= kQuaternionNormTolerance)) {
    return XmlError(what, ori.second, "object ", index,
                    ": field 'ori_in_world' is not a unit quaternion (norm ", quat.norm(),
                    "; tolerance ", kQuaternionNormTolerance, ")");
  }
  out.T_C_O = SE3(quat.normalized(), Vec3d(p[0], p[1], p[2]));
  return out;
}

// ---------------------------------------------------------------------------
// npy helpers.

// Reads a float64 (or float32) array of the given shape.
absl::StatusOr<std::vector<double>> ReadFloatNpy(const std::string& path,
                                                 const std::vector<int64_t>& shape,
                                                 std::vector<size_t>* shape_out) {
  NGF_ASSIGN_OR_RETURN(const NpyArray a, ReadNpy(path));
  if (a.dtype != NpyDtype::kFloat64 && a.dtype != NpyDtype::kFloat32) {
    return InvalidArgument(path, ": expected dtype float64 (or float32), found ",
                           NpyDtypeName(a.dtype));
  }
  NGF_RETURN_IF_ERROR(a.ExpectShape(shape, path));
  if (shape_out != nullptr) *shape_out = a.shape;
  return a.ToDouble();
}

absl::StatusOr<SE3> PoseFromRowMajor(const double* v, const std::string& what) {
  Mat4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = v[4 * r + c];
  }
  absl::StatusOr<SE3> pose = SE3::FromMatrix(m, kPoseTolerance);
  if (!pose.ok()) return Annotate(pose.status(), what);
  if (!(pose->t().cwiseAbs().maxCoeff() <= kMaxPositionM)) {
    return InvalidArgument(what, ": translation (", pose->t().x(), ", ", pose->t().y(), ", ",
                           pose->t().z(), ") m is beyond +-", kMaxPositionM, " m");
  }
  const Mat3d& R = pose->R();
  if ((R.transpose() * R - Mat3d::Identity()).cwiseAbs().maxCoeff() > 1e-12) {
    Eigen::JacobiSVD<Mat3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    pose->R() = svd.matrixU() * svd.matrixV().transpose();
  }
  return pose;
}

void AppendRowMajor(const SE3& pose, std::vector<double>* out) {
  const Mat4d m = pose.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out->push_back(m(r, c));
  }
}

// Width and height from a PNG's IHDR chunk; false if it is not a PNG.
bool PngSize(const std::string& path, int* width, int* height) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  unsigned char b[24];
  const size_t n = std::fread(b, 1, sizeof(b), f);
  std::fclose(f);
  static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n != sizeof(b) || std::memcmp(b, kSig, 8) != 0 || std::memcmp(b + 12, "IHDR", 4) != 0) {
    return false;
  }
  const auto be32 = [&](int o) {
    return (uint32_t{b[o]} << 24) | (uint32_t{b[o + 1]} << 16) | (uint32_t{b[o + 2]} << 8) |
           uint32_t{b[o + 3]};
  };
  const uint32_t w = be32(16), h = be32(20);
  if (w == 0 || h == 0 || w > (1u << 20) || h > (1u << 20)) return false;
  *width = static_cast<int>(w);
  *height = static_cast<int>(h);
  return true;
}

template <typename T>
absl::Status CheckViewImage(const Image<T>& image, const CameraIntrinsics& in, int channels,
                            const std::string& what) {
  if (image.width() != in.width || image.height() != in.height || image.channels() != channels) {
    return InvalidArgument(what, ": image is ", image.width(), "x", image.height(), "x",
                           image.channels(), ", expected ", in.width, "x", in.height, "x", channels,
                           " (scene intrinsics)");
  }
  return absl::OkStatus();
}

}  // namespace

std::string GraspNetCameraDir(const std::string& root, int scene_id, const std::string& camera) {
  return absl::StrCat(SceneDir(root, scene_id), "/", camera);
}

std::string FormatAnnotationXml(const std::vector<GraspNetObjectPose>& objects) {
  std::string out = "<?xml version=\"1.0\" ?>\n<scene>\n";
  for (const GraspNetObjectPose& o : objects) {
    out += "\t<obj>\n";
    absl::StrAppend(&out, "\t\t<obj_id>", o.object_id, "</obj_id>\n");
    out += "\t\t<obj_name>";
    AppendEscaped(o.name, &out);
    out += "</obj_name>\n\t\t<obj_path>";
    AppendEscaped(o.path, &out);
    out += "</obj_path>\n\t\t<pos_in_world>";
    const Vec3d& t = o.T_C_O.t();
    for (int k = 0; k < 3; ++k) {
      if (k > 0) out += ' ';
      AppendDouble(t[k], &out);
    }
    out += "</pos_in_world>\n\t\t<ori_in_world>";
    const Quatd q = o.T_C_O.quaternion();
    const double wxyz[4] = {q.w(), q.x(), q.y(), q.z()};
    for (int k = 0; k < 4; ++k) {
      if (k > 0) out += ' ';
      AppendDouble(wxyz[k], &out);
    }
    out += "</ori_in_world>\n\t</obj>\n";
  }
  out += "</scene>\n";
  return out;
}

absl::StatusOr<std::vector<GraspNetObjectPose>> ParseAnnotationXml(std::string_view xml,
                                                                   const std::string& what) {
  tinyxml2::XMLDocument doc(/*processEntities=*/false);
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
    // ErrorStr() is "Error=XML_ERROR_MISMATCHED_ELEMENT ErrorID=14 (0xe) Line number=1:
    // XMLElement name=obj_id"; keep the name and what follows the line number.
    std::string_view detail = doc.ErrorStr();
    if (const size_t colon = detail.find(": "); colon != std::string_view::npos) {
      detail.remove_prefix(colon + 2);
    } else {
      detail = {};
    }
    return InvalidArgument(what, ": line ", doc.ErrorLineNum(), ": malformed XML (",
                           doc.ErrorName(), detail.empty() ? "" : ": ", Av(detail), ")");
  }
  const tinyxml2::XMLElement* scene = doc.RootElement();
  if (scene == nullptr) return InvalidArgument(what, ": no root element");
  if (std::string_view(scene->Name()) != "scene") {
    return XmlError(what, scene, "expected root element <scene>, found <", scene->Name(), ">");
  }
  if (const tinyxml2::XMLElement* extra = scene->NextSiblingElement(); extra != nullptr) {
    return XmlError(what, extra, "a second root element <", extra->Name(), "> after <scene>");
  }
  std::vector<GraspNetObjectPose> objects;
  for (const tinyxml2::XMLElement* obj = scene->FirstChildElement(); obj != nullptr;
       obj = obj->NextSiblingElement()) {
    if (std::string_view(obj->Name()) != "obj") {
      return XmlError(what, obj, "unexpected element <", obj->Name(), "> in <scene>");
    }
    if (objects.size() == kMaxAnnotationObjects) {
      return XmlError(what, obj, "more than ", kMaxAnnotationObjects, " objects");
    }
    NGF_ASSIGN_OR_RETURN(GraspNetObjectPose pose, ParseObject(*obj, objects.size(), what));
    objects.push_back(std::move(pose));
  }
  return objects;
}

// ---------------------------------------------------------------------------
// Reader.

absl::StatusOr<GraspNetSceneReader> GraspNetSceneReader::Open(const std::string& root, int scene_id,
                                                              const std::string& camera) {
  if (root.empty()) return InvalidArgument("GraspNet root folder is empty");
  if (scene_id < 0 || scene_id > 9999) {
    return InvalidArgument("GraspNet scene id must be in [0, 9999], got ", scene_id);
  }
  NGF_RETURN_IF_ERROR(ValidatePathComponent(camera, "GraspNet camera name"));
  GraspNetSceneReader reader;
  reader.dir_ = GraspNetCameraDir(root, scene_id, camera);
  GraspNetSceneMeta& meta = reader.meta_;
  meta.scene_id = scene_id;
  meta.camera = camera;
  {
    std::error_code ec;
    if (!fs::is_directory(reader.dir_, ec)) {
      return NotFound(reader.dir_, ": GraspNet scene camera folder not found");
    }
  }

  const std::string camk_path = reader.dir_ + "/camK.npy";
  NGF_ASSIGN_OR_RETURN(const std::vector<double> k, ReadFloatNpy(camk_path, {3, 3}, nullptr));
  Mat3d K;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K(r, c) = k[3 * r + c];
  }

  const std::string poses_path = reader.dir_ + "/camera_poses.npy";
  std::vector<size_t> poses_shape;
  NGF_ASSIGN_OR_RETURN(const std::vector<double> poses,
                       ReadFloatNpy(poses_path, {-1, 4, 4}, &poses_shape));
  if (poses_shape[0] == 0) return InvalidArgument(poses_path, ": holds no camera poses (0,4,4)");
  meta.camera_poses.reserve(poses_shape[0]);
  for (size_t i = 0; i < poses_shape[0]; ++i) {
    NGF_ASSIGN_OR_RETURN(
        SE3 pose, PoseFromRowMajor(poses.data() + 16 * i, absl::StrCat(poses_path, ": view ", i)));
    meta.camera_poses.push_back(pose);
  }

  const std::string table_path = reader.dir_ + "/cam0_wrt_table.npy";
  NGF_ASSIGN_OR_RETURN(const std::vector<double> table, ReadFloatNpy(table_path, {4, 4}, nullptr));
  NGF_ASSIGN_OR_RETURN(meta.cam0_wrt_table, PoseFromRowMajor(table.data(), table_path));

  const std::string ids_path = SceneDir(root, scene_id) + "/object_id_list.txt";
  NGF_ASSIGN_OR_RETURN(const std::string ids_text, ReadFile(ids_path));
  {
    size_t pos = 0;
    int line_no = 0;
    while (pos < ids_text.size()) {
      size_t nl = ids_text.find('\n', pos);
      if (nl == std::string::npos) nl = ids_text.size();
      const std::string_view line(ids_text.data() + pos, nl - pos);
      pos = nl + 1;
      ++line_no;
      if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
      int64_t id;
      if (!ParseInt(line, &id) || id < 0 || id > 1000000) {
        return InvalidArgument(ids_path, ": line ", line_no, ": '", Av(line),
                               "' is not a non-negative integer object id");
      }
      if (std::find(meta.object_ids.begin(), meta.object_ids.end(), id) != meta.object_ids.end()) {
        return InvalidArgument(ids_path, ": line ", line_no, ": object id ", id, " repeats");
      }
      if (meta.object_ids.size() == kMaxAnnotationObjects) {
        return InvalidArgument(ids_path, ": more than ", kMaxAnnotationObjects, " object ids");
      }
      meta.object_ids.push_back(static_cast<int>(id));
    }
    if (meta.object_ids.empty()) return InvalidArgument(ids_path, ": holds no object ids");
  }

  int width = kDefaultWidth, height = kDefaultHeight;
  for (int i = 0; i < meta.num_views(); ++i) {
    const std::string depth_path = ViewFile(reader.dir_, "depth", i, "png");
    if (!IsRegularFile(depth_path)) continue;
    if (!PngSize(depth_path, &width, &height)) {
      NGF_ASSIGN_OR_RETURN(const DepthImage d, ReadDepthPng(depth_path));
      width = d.width();
      height = d.height();
    }
    break;
  }
  absl::StatusOr<CameraIntrinsics> in = CameraIntrinsics::FromK(K, width, height);
  if (!in.ok()) return Annotate(in.status(), camk_path);
  meta.intrinsics = *in;
  return reader;
}

bool GraspNetSceneReader::HasView(int ann_id) const {
  return ann_id >= 0 && ann_id < meta_.num_views() &&
         IsRegularFile(ViewFile(dir_, "depth", ann_id, "png"));
}

absl::StatusOr<std::vector<GraspNetObjectPose>> GraspNetSceneReader::ReadAnnotation(
    int ann_id) const {
  if (ann_id < 0 || ann_id >= meta_.num_views()) {
    return OutOfRange(dir_, ": view id ", ann_id, " out of range [0, ", meta_.num_views(), ")");
  }
  const std::string path = ViewFile(dir_, "annotations", ann_id, "xml");
  NGF_ASSIGN_OR_RETURN(const std::string xml, ReadFile(path));
  NGF_ASSIGN_OR_RETURN(std::vector<GraspNetObjectPose> objects, ParseAnnotationXml(xml, path));
  // The annotation names the scene's objects, each once.
  std::vector<int> seen;
  for (size_t i = 0; i < objects.size(); ++i) {
    const int id = objects[i].object_id;
    if (std::find(meta_.object_ids.begin(), meta_.object_ids.end(), id) == meta_.object_ids.end()) {
      return InvalidArgument(path, ": object ", i, " has obj_id ", id,
                             ", which object_id_list.txt of the scene does not list");
    }
    if (std::find(seen.begin(), seen.end(), id) != seen.end()) {
      return InvalidArgument(path, ": object ", i, ": obj_id ", id, " appears twice");
    }
    seen.push_back(id);
  }
  return objects;
}

absl::StatusOr<GraspNetView> GraspNetSceneReader::ReadView(int ann_id) const {
  if (ann_id < 0 || ann_id >= meta_.num_views()) {
    return OutOfRange(dir_, ": view id ", ann_id, " out of range [0, ", meta_.num_views(), ")");
  }
  GraspNetView view;
  const std::string rgb_path = ViewFile(dir_, "rgb", ann_id, "png");
  const std::string depth_path = ViewFile(dir_, "depth", ann_id, "png");
  const std::string label_path = ViewFile(dir_, "label", ann_id, "png");
  NGF_ASSIGN_OR_RETURN(view.rgb, ReadColorPng(rgb_path));
  NGF_RETURN_IF_ERROR(CheckViewImage(view.rgb, meta_.intrinsics, 3, rgb_path));
  NGF_ASSIGN_OR_RETURN(view.depth_m, ReadDepthPng(depth_path));
  NGF_RETURN_IF_ERROR(CheckViewImage(view.depth_m, meta_.intrinsics, 1, depth_path));
  NGF_ASSIGN_OR_RETURN(view.label, ReadLabelPng(label_path));
  NGF_RETURN_IF_ERROR(CheckViewImage(view.label, meta_.intrinsics, 1, label_path));
  NGF_ASSIGN_OR_RETURN(view.objects, ReadAnnotation(ann_id));
  return view;
}

// ---------------------------------------------------------------------------
// Writer.

absl::StatusOr<GraspNetSceneWriter> GraspNetSceneWriter::Create(const std::string& root,
                                                                const GraspNetSceneMeta& meta) {
  if (meta.scene_id < 0 || meta.scene_id > 9999) {
    return InvalidArgument("GraspNet scene id must be in [0, 9999], got ", meta.scene_id);
  }
  if (root.empty()) return InvalidArgument("GraspNet root folder is empty");
  NGF_RETURN_IF_ERROR(ValidatePathComponent(meta.camera, "GraspNet camera name"));
  NGF_RETURN_IF_ERROR(Annotate(meta.intrinsics.Validate(), "GraspNet scene meta"));
  if (meta.camera_poses.empty()) {
    return InvalidArgument("GraspNet scene meta has no camera poses");
  }
  for (size_t i = 0; i < meta.camera_poses.size(); ++i) {
    absl::StatusOr<SE3> p = SE3::FromMatrix(meta.camera_poses[i].matrix(), kPoseTolerance);
    if (!p.ok()) {
      return Annotate(p.status(), absl::StrCat("GraspNet scene meta camera_poses[", i, "]"));
    }
  }
  {
    absl::StatusOr<SE3> p = SE3::FromMatrix(meta.cam0_wrt_table.matrix(), kPoseTolerance);
    if (!p.ok()) return Annotate(p.status(), "GraspNet scene meta cam0_wrt_table");
  }
  for (size_t i = 0; i < meta.object_ids.size(); ++i) {
    if (meta.object_ids[i] < 0) {
      return InvalidArgument("GraspNet scene meta object_ids[", i, "] is ", meta.object_ids[i],
                             ", must be >= 0");
    }
  }

  GraspNetSceneWriter writer;
  writer.dir_ = GraspNetCameraDir(root, meta.scene_id, meta.camera);
  writer.meta_ = meta;
  for (const char* sub : {"rgb", "depth", "label", "annotations"}) {
    const std::string d = absl::StrCat(writer.dir_, "/", sub);
    std::error_code ec;
    fs::create_directories(d, ec);
    if (ec || !fs::is_directory(d)) {
      return absl::UnavailableError(
          absl::StrCat(d, ": cannot create folder: ", ec ? ec.message() : "not a directory"));
    }
  }

  const Mat3d K = meta.intrinsics.K();
  std::vector<double> k;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) k.push_back(K(r, c));
  }
  NGF_RETURN_IF_ERROR(WriteNpy(writer.dir_ + "/camK.npy", absl::Span<const double>(k), {3, 3}));
  std::vector<double> poses;
  poses.reserve(16 * meta.camera_poses.size());
  for (const SE3& p : meta.camera_poses) AppendRowMajor(p, &poses);
  NGF_RETURN_IF_ERROR(WriteNpy(writer.dir_ + "/camera_poses.npy", absl::Span<const double>(poses),
                               {meta.camera_poses.size(), 4, 4}));
  std::vector<double> table;
  AppendRowMajor(meta.cam0_wrt_table, &table);
  NGF_RETURN_IF_ERROR(
      WriteNpy(writer.dir_ + "/cam0_wrt_table.npy", absl::Span<const double>(table), {4, 4}));
  std::string ids;
  for (int id : meta.object_ids) absl::StrAppend(&ids, id, "\n");
  NGF_RETURN_IF_ERROR(WriteFileAtomic(SceneDir(root, meta.scene_id) + "/object_id_list.txt", ids));
  return writer;
}

absl::Status GraspNetSceneWriter::WriteView(int ann_id, const GraspNetView& view) const {
  if (ann_id < 0 || ann_id >= meta_.num_views()) {
    return OutOfRange(dir_, ": view id ", ann_id, " out of range [0, ", meta_.num_views(), ")");
  }
  const std::string rgb_path = ViewFile(dir_, "rgb", ann_id, "png");
  const std::string depth_path = ViewFile(dir_, "depth", ann_id, "png");
  const std::string label_path = ViewFile(dir_, "label", ann_id, "png");
  NGF_RETURN_IF_ERROR(CheckViewImage(view.rgb, meta_.intrinsics, 3, rgb_path));
  NGF_RETURN_IF_ERROR(CheckViewImage(view.depth_m, meta_.intrinsics, 1, depth_path));
  NGF_RETURN_IF_ERROR(CheckViewImage(view.label, meta_.intrinsics, 1, label_path));
  NGF_RETURN_IF_ERROR(WriteColorPng(rgb_path, view.rgb));
  NGF_RETURN_IF_ERROR(WriteDepthPng(depth_path, view.depth_m));
  NGF_RETURN_IF_ERROR(WriteLabelPng(label_path, view.label));
  return WriteAnnotation(ann_id, view.objects);
}

absl::Status GraspNetSceneWriter::WriteAnnotation(
    int ann_id, const std::vector<GraspNetObjectPose>& objects) const {
  if (ann_id < 0 || ann_id >= meta_.num_views()) {
    return OutOfRange(dir_, ": view id ", ann_id, " out of range [0, ", meta_.num_views(), ")");
  }
  return WriteFileAtomic(ViewFile(dir_, "annotations", ann_id, "xml"),
                         FormatAnnotationXml(objects));
}

}  // namespace ngf::io
