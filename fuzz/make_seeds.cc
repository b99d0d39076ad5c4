// Writes the seed corpora of the fuzz targets, made by ngf's own writers:
//   ngf_fuzz_seeds <out>   ->  <out>/<target>/seed_<k> for every target of fuzz/CMakeLists.txt
// Seeds are small valid inputs (and a few edge cases) so the fuzzer starts inside each format.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "ngf/active/episode_io.h"
#include "ngf/api/proto_convert.h"
#include "ngf/core/checksum.h"
#include "ngf/geometry/mesh_ops.h"
#include "ngf/geometry/sdf_from_mesh.h"
#include "ngf/grasp/grasp.h"
#include "ngf/grasp/grasp_labels.h"
#include "ngf/io/graspnet_scene.h"
#include "ngf/io/image_io.h"
#include "ngf/io/npy.h"
#include "ngf/io/obj.h"
#include "ngf/io/ply.h"
#include "ngf/io/sdf_file.h"
#include "ngf/scene/scene.h"

namespace {

using namespace ngf;
namespace fs = std::filesystem;

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Check(const absl::Status& st) {
  if (!st.ok()) {
    std::fprintf(stderr, "ngf_fuzz_seeds: %s\n", std::string(st.message()).c_str());
    std::exit(1);
  }
}

class Seeds {
 public:
  Seeds(std::string root, std::string scratch) : root_(std::move(root)), tmp_(std::move(scratch)) {}
  void Add(const std::string& target, const std::string& bytes) {
    const std::string dir = root_ + "/" + target;
    fs::create_directories(dir);
    fuzz::WriteScratchFile(dir + "/seed_" + std::to_string(count_[target]++), bytes);
  }
  // Runs `write` on a scratch path and returns the file's bytes.
  template <typename F>
  std::string Written(const std::string& name, F&& write) {
    const std::string path = tmp_ + "/" + name;
    Check(write(path));
    return ReadBytes(path);
  }
  const std::string& tmp() const { return tmp_; }

 private:
  std::string root_, tmp_;
  std::map<std::string, int> count_;
};

TriangleMesh ColouredTetra() {
  TriangleMesh m;
  m.vertices = {Vec3f(0, 0, 0), Vec3f(0.05f, 0, 0), Vec3f(0, 0.05f, 0), Vec3f(0, 0, 0.05f)};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  m.normals = {Vec3f(0, 0, -1), Vec3f(1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, 0, 1)};
  m.colors = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {9, 9, 9}};
  m.vertex_scalars = {{"graspness", {0.1f, 0.2f, 0.3f, 0.4f}}};
  return m;
}

void PlySeeds(Seeds& s) {
  const TriangleMesh box = geometry::MakeBox(Vec3f(0, 0, 0), Vec3f(0.05f, 0.04f, 0.03f));
  for (const TriangleMesh& m : {box, ColouredTetra()}) {
    for (io::PlyFormat f : {io::PlyFormat::kBinaryLittleEndian, io::PlyFormat::kAscii}) {
      s.Add("ply", s.Written("m.ply", [&](const std::string& p) { return io::WritePly(p, m, f); }));
    }
  }
  s.Add("ply",
        "ply\nformat ascii 1.0\ncomment quads and a skipped element\nelement vertex 4\n"
        "property double x\nproperty double y\nproperty double z\nproperty uchar red\n"
        "property uchar green\nproperty uchar blue\nelement face 1\n"
        "property list uchar int vertex_indices\nelement extra 2\nproperty list ushort float v\n"
        "end_header\n0 0 0 1 2 3\n1 0 0 4 5 6\n1 1 0 7 8 9\n0 1 0 0 0 0\n4 0 1 2 3\n2 0.5 1\n0\n");
}

void NpySeeds(Seeds& s) {
  const std::vector<float> f = {1, 2, 3, 4, 5, 6};
  const std::vector<double> d = {0.5, -1e-3, 1e300};
  const std::vector<int32_t> i = {-1, 7, 1 << 30, 0};
  const std::vector<uint8_t> u = {0, 1, 1, 0, 255};
  const std::vector<uint8_t> b = {0, 1, 1, 0, 1};
  s.Add("npy", s.Written("a.npy", [&](auto& p) { return io::WriteNpy(p, f, {2, 3}); }));
  s.Add("npy", s.Written("a.npy", [&](auto& p) { return io::WriteNpy(p, d, {3}); }));
  s.Add("npy", s.Written("a.npy", [&](auto& p) { return io::WriteNpy(p, i, {2, 2}); }));
  s.Add("npy", s.Written("a.npy", [&](auto& p) { return io::WriteNpy(p, b, {5}, true); }));
  s.Add("npy", s.Written("a.npy", [&](auto& p) { return io::WriteNpy(p, u, {1, 5, 1}); }));
  grasp::Grasp g;
  g.score = 0.9;
  g.width = 0.05;
  g.t = Vec3d(0.1, 0.0, 0.4);
  const grasp::GraspGroup group(std::vector<grasp::Grasp>{g, g});
  s.Add("npy", s.Written("g.npy", [&](auto& p) { return grasp::WriteGraspNpy(p, group); }));
}

void JsonSeeds(Seeds& s) {
  s.Add("json",
        R"({"units": "metres", "objects": [{"name": "box", "file": "m/box.ply", "split": "seen",)"
        R"( "mass_kg": 0.2, "extent_m": [0.05, 0.05, 0.05], "vertices": 8, "faces": 12},)"
        R"( {"name": "cup", "file": "m/cup.ply", "split": "novel"}]})");
  s.Add("json", R"([null, true, false, -0, 1e-7, 18446744073709551615, -9223372036854775808,)"
                R"( "\u00e9\ud83d\ude00\n", {"": [], "a": {"b": [1.5e300]}}])");
  s.Add("json", "3.25");
}

std::vector<io::GraspNetObjectPose> SomePoses() {
  std::vector<io::GraspNetObjectPose> objects;
  for (int k = 0; k < 3; ++k) {
    io::GraspNetObjectPose o;
    o.object_id = 3 * k;
    o.name = k == 1 ? "a&b <cup>" : "obj" + std::to_string(k);
    o.path = "/models/" + std::to_string(k) + "/nontextured.ply";
    o.T_C_O = LookAt(Vec3d(0.1 * k, 0.2, 0.5), Vec3d(0, 0, 0.02 * k));
    objects.push_back(o);
  }
  return objects;
}

void ObjAndSdfSeeds(Seeds& s) {
  const TriangleMesh m = geometry::MakeBox(Vec3f(0, 0, 0), Vec3f(0.02f, 0.01f, 0.03f));
  s.Add("obj", s.Written("m.obj", [&](const std::string& p) { return io::WriteObj(p, m); }));
  s.Add("obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf -3//1 -2//1 -1//1\n");
  auto grid = geometry::ComputeSdf(m, {.dim = 8, .padding = 2});
  if (grid.ok()) s.Add("sdf", io::FormatSdf(*grid));
  s.Add("sdf", "2 1 1\n0 0 0\n0.5\n-1e-05\n0.25\n");
}

void EpisodeCsvSeeds(Seeds& s) {
  active::EpisodeResult r{
      .scene_id = 130, .split = "test_similar", .policy = "close_loop", .steps = {}};
  for (int k = 0; k < 3; ++k) {
    active::EpisodeStep st;
    st.step = k;
    st.view = k == 2 ? -1 : 4 * k;
    st.views = k + 1;
    st.gain = k == 0 ? std::nan("") : 12.5 * k;
    st.camera_W = Vec3d(0.1 * k, -0.2, 0.45);
    st.score.graspnet.ap = 0.1 * k;
    st.score.grasps = 10 * k;
    st.stop_hint = k == 1;
    st.observe_ms = 420.5;
    r.steps.push_back(st);
  }
  s.Add("episode_csv", active::FormatEpisodeCsv(r));
  s.Add("episode_csv", active::EpisodeCsvHeader() + "\n");
}

void XmlSeeds(Seeds& s) {
  s.Add("xml", io::FormatAnnotationXml(SomePoses()));
  s.Add("xml",
        "<?xml version=\"1.0\" ?>\n<!-- graspnetAPI -->\n<scene>\n <obj>\n  <obj_id>0</obj_id>\n"
        "  <obj_name>000.ply</obj_name>\n  <pos_in_world>0.0319 0.1122 0.5152</pos_in_world>\n"
        "  <ori_in_world>0.7071 0 0 0.7071</ori_in_world>\n </obj>\n</scene>\n");
  s.Add("xml", "<scene/>");
}

io::GraspNetView SmallView(const CameraIntrinsics& in) {
  io::GraspNetView v;
  v.rgb = ColorImage(in.width, in.height, 3, 40);
  v.depth_m = DepthImage(in.width, in.height, 1, 0.45f);
  v.label = LabelImage(in.width, in.height, 1, 0);
  for (int u = 0; u < in.width / 2; ++u) v.label.at(u, in.height / 2) = 1;
  v.objects = SomePoses();
  return v;
}

void PngAndGraspNetSeeds(Seeds& s) {
  io::GraspNetSceneMeta meta;
  meta.scene_id = 0;
  meta.intrinsics = CameraIntrinsics{16, 12, 14.0, 14.5, 7.5, 5.5};
  for (int i = 0; i < 2; ++i) {
    meta.camera_poses.push_back(LookAt(Vec3d(0.3 * i, 0.1, 0.4), Vec3d::Zero()));
  }
  meta.cam0_wrt_table = meta.camera_poses[0];
  meta.object_ids = {0, 3, 6};
  const std::string root = s.tmp() + "/gn";
  auto writer = io::GraspNetSceneWriter::Create(root, meta);
  Check(writer.status());
  const io::GraspNetView view = SmallView(meta.intrinsics);
  Check(writer->WriteView(0, view));
  const std::string cam = writer->dir();
  std::vector<std::string> parts;
  for (const char* f : fuzz::kGraspNetFolderFiles) parts.push_back(ReadBytes(cam + "/" + f));
  s.Add("graspnet", fuzz::Frame(parts));
  parts.resize(5);  // no images: the scene opens, the view does not exist
  s.Add("graspnet", fuzz::Frame(parts));
  // PNGs: the first byte picks depth (0), colour (1), label (2) or raw 16-bit (3).
  s.Add("png", std::string(1, '\0') + ReadBytes(cam + "/depth/0000.png"));
  s.Add("png", std::string(1, '\1') + ReadBytes(cam + "/rgb/0000.png"));
  s.Add("png", std::string(1, '\2') + ReadBytes(cam + "/label/0000.png"));
  s.Add("png", std::string(1, '\3') + ReadBytes(cam + "/depth/0000.png"));
}

void SceneStateSeeds(Seeds& s) {
  scene::SceneConfig c;
  c.mapper.field.bounds_W = Bounds3f(Vec3f(-0.1f, -0.1f, -0.01f), Vec3f(0.1f, 0.1f, 0.1f));
  c.mapper.field.fine_res_m = c.mapper.field.color_fine_res_m = 0.02f;
  c.mapper.first_view_iterations = 2;
  c.mapper.iterations_per_phase = 1;
  c.mapper.rays_per_iteration = 64;
  c.mapper.num_slots = 1;
  auto empty = scene::Scene::Create(c, nullptr);
  Check(empty.status());
  s.Add("scene_state",
        s.Written("s.ngfscene", [&](const std::string& p) { return (*empty)->Save(p); }));
  RgbdFrame f;
  f.intrinsics = CameraIntrinsics{8, 6, 7.0, 7.0, 3.5, 2.5};
  f.T_W_C = LookAt(Vec3d(0.05, 0.02, 0.3), Vec3d::Zero());
  f.depth_m = DepthImage(8, 6, 1, 0.3f);
  f.rgb = ColorImage(8, 6, 3, 128);
  Check((*empty)->ObserveWithTarget(f, FloatImage()).status());
  s.Add("scene_state",
        s.Written("s.ngfscene", [&](const std::string& p) { return (*empty)->Save(p); }));
}

void LabelCacheSeeds(Seeds& s) {
  const TriangleMesh box =
      geometry::MakeBox(Vec3f(-0.02f, -0.02f, -0.02f), Vec3f(0.02f, 0.02f, 0.02f));
  grasp::GraspLabelParams params;
  params.max_points = 3;
  params.point_spacing_m = 0.01;
  auto labels = grasp::ComputeObjectGraspLabels(box, params);
  Check(labels.status());
  const std::string ngl = s.Written(
      "l.ngl", [&](const std::string& p) { return grasp::SaveObjectGraspLabels(p, *labels); });
  // First byte: bit 0 = collision cache, bit 1 = the target appends the checksum.
  s.Add("label_cache", std::string(1, '\0') + ngl);
  s.Add("label_cache", std::string(1, '\2') + ngl.substr(0, ngl.size() - 8));
  const auto shared = std::make_shared<const grasp::ObjectGraspLabels>(*labels);
  const grasp::SceneCollisionLabels col =
      grasp::ComputeSceneCollisionLabels({{shared, SE3(Mat3d::Identity(), Vec3d(0, 0, 0.02))}});
  const std::string ncl = s.Written(
      "c.ncl", [&](const std::string& p) { return grasp::SaveSceneCollisionLabels(p, col); });
  s.Add("label_cache", std::string(1, '\1') + ncl);
  s.Add("label_cache", std::string(1, '\3') + ncl.substr(0, ncl.size() - 8));
}

void FlagSeeds(Seeds& s) {
  const auto join = [](const std::vector<std::string>& w) {
    std::string out;
    for (size_t i = 0; i < w.size(); ++i) out += (i ? std::string(1, '\0') : "") + w[i];
    return out;
  };
  s.Add("flags", join({"--scene", "100", "--json", "--views=0,5,10-12", "--voxel", "0.004"}));
  s.Add("flags", join({"--seed=-9007199254740991", "--out", "x/y", "pos", "--json=false"}));
  s.Add("flags", join({"--views", "0-255"}));
}

}  // namespace

// request_fuzzer: a byte choosing the message, then its encoding.
void RequestSeeds(Seeds& s) {
  RgbdFrame f;
  f.intrinsics.width = 8;
  f.intrinsics.height = 6;
  f.intrinsics.fx = f.intrinsics.fy = 10;
  f.intrinsics.cx = 4;
  f.intrinsics.cy = 3;
  f.T_W_C = SE3::Translation(Vec3d(0, 0, 0.4));
  f.depth_m = DepthImage(8, 6, 1, 0.4f);
  f.rgb = ColorImage(8, 6, 3, 100);
  v1::ObserveRequest req;
  req.set_scene_id("s");
  api::ToProto(f.intrinsics, req.mutable_intrinsics());
  api::ToProto(f.T_W_C, req.mutable_t_w_c());
  v1::DepthImage* d = req.mutable_depth();
  d->set_width(8);
  d->set_height(6);
  d->set_encoding(v1::DEPTH_RAW_Z16);
  d->set_data(std::string(8 * 6 * 2, '\x90'));
  api::ToProto(f.rgb, req.mutable_color());
  s.Add("request", std::string(1, '\0') + req.SerializeAsString());
  auto png = io::EncodeDepthPng(f.depth_m);
  Check(png.status());
  d->set_encoding(v1::DEPTH_PNG16);
  d->set_data(*png);
  s.Add("request", std::string(1, '\0') + req.SerializeAsString());
  v1::CreateSceneRequest create;
  create.set_scene_id("table-1");
  create.mutable_bounds()->set_max_x(0.5);
  create.mutable_bounds()->set_max_y(0.5);
  create.mutable_bounds()->set_max_z(0.3);
  api::ToProto(f.intrinsics, create.mutable_intrinsics());
  s.Add("request", std::string(1, '\1') + create.SerializeAsString());
  v1::Transform t;
  api::ToProto(f.T_W_C, &t);
  s.Add("request", std::string(1, '\2') + t.SerializeAsString());
  grasp::Grasp g;
  g.score = 0.5;
  g.width = 0.05;
  v1::Grasp pg;
  api::ToProto(g, &pg);
  s.Add("request", std::string(1, '\3') + pg.SerializeAsString());
  // A minimal JPEG header (SOI, SOF0 32x24) for the frame-size scan.
  const unsigned char jpeg[] = {0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x0B, 0x08, 0x00, 0x18,
                                0x00, 0x20, 0x01, 0x01, 0x11, 0x00, 0xFF, 0xD9};
  s.Add("request",
        std::string(1, '\4') + std::string(reinterpret_cast<const char*>(jpeg), sizeof(jpeg)));
}

// The small networks of the ONNX contract tests (a U-Net of the shipped architecture at other
// widths, single convolutions, wrong channel counts and output sizes).
void OnnxSeeds(Seeds& s) {
  for (const auto& entry : fs::directory_iterator(NGF_GRASPNESS_TEST_NETS)) {
    if (entry.path().extension() == ".onnx") s.Add("onnx", ReadBytes(entry.path().string()));
  }
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: ngf_fuzz_seeds <out folder>\n");
    return 2;
  }
  Seeds s(argv[1], fuzz::ScratchDir());
  PlySeeds(s);
  NpySeeds(s);
  JsonSeeds(s);
  XmlSeeds(s);
  ObjAndSdfSeeds(s);
  EpisodeCsvSeeds(s);
  PngAndGraspNetSeeds(s);
  SceneStateSeeds(s);
  LabelCacheSeeds(s);
  FlagSeeds(s);
  RequestSeeds(s);
  OnnxSeeds(s);
  fs::remove_all(fuzz::ScratchDir());
  return 0;
}
