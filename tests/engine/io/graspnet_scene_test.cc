#include "ngf/io/graspnet_scene.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "ngf/io/image_io.h"
#include "ngf/io/npy.h"
#include "testing/test_paths.h"

namespace ngf::io {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

GraspNetSceneMeta MakeMeta() {
  GraspNetSceneMeta meta;
  meta.scene_id = 42;
  meta.camera = "realsense";
  meta.intrinsics = CameraIntrinsics{64, 48, 50.25, 51.5, 31.75, 23.125};
  for (int i = 0; i < 3; ++i) {
    const double a = 0.4 * i;
    const SE3 T_W_Ci = LookAt(Vec3d(0.4 * std::cos(a), 0.4 * std::sin(a), 0.45), Vec3d::Zero());
    meta.camera_poses.push_back(T_W_Ci);
  }
  meta.cam0_wrt_table = meta.camera_poses[0];
  // camera_poses are T_C0_Ci.
  const SE3 T_C0_W = meta.camera_poses[0].inverse();
  for (SE3& p : meta.camera_poses) p = T_C0_W * p;
  meta.object_ids = {3, 0, 57};
  return meta;
}

GraspNetView MakeView(const GraspNetSceneMeta& meta, int seed) {
  const int w = meta.intrinsics.width, h = meta.intrinsics.height;
  GraspNetView view;
  view.rgb = ColorImage(w, h, 3);
  view.depth_m = DepthImage(w, h, 1);
  view.label = LabelImage(w, h, 1);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      for (int c = 0; c < 3; ++c) view.rgb.at(u, v, c) = static_cast<uint8_t>(u * 3 + v * c + seed);
      // Whole millimetres so the PNG round trip is exact.
      view.depth_m.at(u, v) =
          (u + v) % 7 == 0 ? 0.0f : static_cast<float>(300 + u + 10 * v + seed) / 1000.0f;
      view.label.at(u, v) = static_cast<uint8_t>((u / 16 + v / 16 + seed) % 4);
    }
  }
  for (size_t k = 0; k < meta.object_ids.size(); ++k) {
    GraspNetObjectPose o;
    o.object_id = meta.object_ids[k];
    o.name = k == 1 ? "a&b <cup>" : "obj_" + std::to_string(o.object_id);
    o.path = "models/" + std::to_string(o.object_id) + "/nontextured.ply";
    const Quatd q = Quatd(Eigen::AngleAxisd(0.3 + k + 0.1 * seed, Vec3d(1, 2, 3 - k).normalized()));
    o.T_C_O = SE3(q, Vec3d(0.0123456789 * k - 0.05, 0.98765432101 - seed * 0.1, 0.45 + 0.011 * k));
    view.objects.push_back(o);
  }
  return view;
}

TEST(GraspNetSceneTest, WriteThenReadIsEqual) {
  const std::string root = testing::MakeTempDir();
  const GraspNetSceneMeta meta = MakeMeta();
  auto writer = GraspNetSceneWriter::Create(root, meta);
  ASSERT_TRUE(writer.ok()) << writer.status();
  EXPECT_EQ(writer->dir(), root + "/scenes/scene_0042/realsense");
  EXPECT_EQ(GraspNetCameraDir(root, 42, "kinect"), root + "/scenes/scene_0042/kinect");
  std::vector<GraspNetView> views;
  for (int id = 0; id < meta.num_views(); ++id) {
    views.push_back(MakeView(meta, id));
    ASSERT_TRUE(writer->WriteView(id, views.back()).ok());
  }

  const std::string dir = writer->dir();
  for (const char* f : {"/camK.npy", "/camera_poses.npy", "/cam0_wrt_table.npy", "/rgb/0000.png",
                        "/depth/0002.png", "/label/0000.png", "/annotations/0002.xml"}) {
    EXPECT_TRUE(fs::exists(dir + f)) << f;
  }
  EXPECT_EQ(ngf::testing::ReadFileBytes(root + "/scenes/scene_0042/object_id_list.txt"),
            "3\n0\n57\n");
  auto poses = ReadNpy(dir + "/camera_poses.npy");
  ASSERT_TRUE(poses.ok());
  EXPECT_TRUE(poses->Expect(NpyDtype::kFloat64, {3, 4, 4}, "camera_poses.npy").ok());
  auto camk = ReadNpy(dir + "/camK.npy");
  ASSERT_TRUE(camk.ok());
  EXPECT_EQ(camk->ToDouble(), (std::vector<double>{50.25, 0, 31.75, 0, 51.5, 23.125, 0, 0, 1}));

  auto reader = GraspNetSceneReader::Open(root, 42);
  ASSERT_TRUE(reader.ok()) << reader.status();
  const GraspNetSceneMeta& m = reader->meta();
  EXPECT_EQ(m.scene_id, 42);
  EXPECT_EQ(m.camera, "realsense");
  EXPECT_EQ(m.intrinsics, meta.intrinsics);
  ASSERT_EQ(m.num_views(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(m.camera_poses[i].MaxAbsDiff(meta.camera_poses[i]), 0.0) << i;
    EXPECT_LT(m.T_W_C(i).MaxAbsDiff(meta.T_W_C(i)), 1e-15);
  }
  EXPECT_EQ(m.cam0_wrt_table.MaxAbsDiff(meta.cam0_wrt_table), 0.0);
  EXPECT_EQ(m.object_ids, meta.object_ids);
  EXPECT_FALSE(reader->HasView(3));
  EXPECT_FALSE(reader->HasView(-1));

  for (int id = 0; id < m.num_views(); ++id) {
    EXPECT_TRUE(reader->HasView(id));
    const GraspNetView& expected = views[id];
    auto view = reader->ReadView(id);
    ASSERT_TRUE(view.ok()) << view.status();
    EXPECT_EQ(view->rgb, expected.rgb);
    EXPECT_EQ(view->label, expected.label);
    EXPECT_EQ(view->depth_m, expected.depth_m);
    ASSERT_EQ(view->objects.size(), expected.objects.size());
    for (size_t k = 0; k < expected.objects.size(); ++k) {
      EXPECT_EQ(view->objects[k].object_id, expected.objects[k].object_id);
      EXPECT_EQ(view->objects[k].name, expected.objects[k].name);
      EXPECT_EQ(view->objects[k].path, expected.objects[k].path);
      EXPECT_LT(view->objects[k].T_C_O.MaxAbsDiff(expected.objects[k].T_C_O), 1e-9) << k;
    }
  }

  // Exports may hold a subset of the views.
  fs::remove(dir + "/depth/0001.png");
  EXPECT_FALSE(reader->HasView(1));
  auto missing_view = reader->ReadView(1);
  ASSERT_FALSE(missing_view.ok());
  EXPECT_EQ(missing_view.status().message(), dir + "/depth/0001.png: file not found");
  auto reopened = GraspNetSceneReader::Open(root, 42);
  ASSERT_TRUE(reopened.ok()) << reopened.status();
  EXPECT_EQ(reopened->meta().intrinsics, meta.intrinsics);
}

TEST(GraspNetSceneTest, ImageSizeDefaultsTo1280x720WithoutDepthImages) {
  const std::string root = testing::MakeTempDir();
  GraspNetSceneMeta meta = MakeMeta();
  meta.camera = "kinect";
  meta.scene_id = 7;
  ASSERT_TRUE(GraspNetSceneWriter::Create(root, meta).ok());
  auto reader = GraspNetSceneReader::Open(root, 7, "kinect");
  ASSERT_TRUE(reader.ok()) << reader.status();
  EXPECT_EQ(reader->meta().intrinsics.width, 1280);
  EXPECT_EQ(reader->meta().intrinsics.height, 720);
  EXPECT_EQ(reader->meta().intrinsics.fx, 50.25);
  EXPECT_FALSE(reader->HasView(0));
}

class GraspNetSceneErrorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = testing::MakeTempDir();
    meta_ = MakeMeta();
    auto writer = GraspNetSceneWriter::Create(root_, meta_);
    ASSERT_TRUE(writer.ok()) << writer.status();
    ASSERT_TRUE(writer->WriteView(0, MakeView(meta_, 0)).ok());
    dir_ = writer->dir();
  }
  std::string OpenError() {
    auto r = GraspNetSceneReader::Open(root_, 42);
    return r.ok() ? "OK" : std::string(r.status().message());
  }
  std::string root_, dir_;
  GraspNetSceneMeta meta_;
};

TEST_F(GraspNetSceneErrorTest, MissingSceneFolder) {
  auto r = GraspNetSceneReader::Open(root_, 43);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr(root_ + "/scenes/scene_0043/realsense"));
}

TEST_F(GraspNetSceneErrorTest, MissingCamK) {
  fs::remove(dir_ + "/camK.npy");
  auto r = GraspNetSceneReader::Open(root_, 42);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(r.status().message(), dir_ + "/camK.npy: file not found");
}

TEST_F(GraspNetSceneErrorTest, CamKDtypeAndShape) {
  const std::vector<float> k32 = {50.25f, 0, 31.75f, 0, 51.5f, 23.125f, 0, 0, 1};
  ASSERT_TRUE(WriteNpy(dir_ + "/camK.npy", k32, {3, 3}).ok());
  EXPECT_EQ(OpenError(), "OK");  // float32 is accepted
  ASSERT_TRUE(WriteNpy(dir_ + "/camK.npy", absl::Span<const float>(k32.data(), 8), {2, 4}).ok());
  EXPECT_EQ(OpenError(), dir_ + "/camK.npy: expected shape (3,3), found (2,4)");
  const std::vector<int32_t> k_int = {50, 0, 31, 0, 51, 23, 0, 0, 1};
  ASSERT_TRUE(WriteNpy(dir_ + "/camK.npy", k_int, {3, 3}).ok());
  EXPECT_EQ(OpenError(), dir_ + "/camK.npy: expected dtype float64 (or float32), found int32");
  const std::vector<double> skew = {50, 1, 31, 0, 51, 23, 0, 0, 1};
  ASSERT_TRUE(WriteNpy(dir_ + "/camK.npy", skew, {3, 3}).ok());
  EXPECT_THAT(OpenError(), HasSubstr(dir_ + "/camK.npy: camera matrix K must be"));
}

TEST_F(GraspNetSceneErrorTest, MissingObjectIdList) {
  fs::remove(root_ + "/scenes/scene_0042/object_id_list.txt");
  EXPECT_EQ(OpenError(), root_ + "/scenes/scene_0042/object_id_list.txt: file not found");
}

TEST_F(GraspNetSceneErrorTest, BadObjectIdLine) {
  ngf::testing::WriteFileBytes(root_ + "/scenes/scene_0042/object_id_list.txt",
                               "3\r\n\n  12 \nseven\n");
  EXPECT_EQ(OpenError(), root_ +
                             "/scenes/scene_0042/object_id_list.txt: line 4: 'seven' is not a "
                             "non-negative integer object id");
  ngf::testing::WriteFileBytes(root_ + "/scenes/scene_0042/object_id_list.txt", "3\r\n\n  12 \n");
  auto r = GraspNetSceneReader::Open(root_, 42);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->meta().object_ids, (std::vector<int>{3, 12}));
}

TEST_F(GraspNetSceneErrorTest, OutOfRangeViewId) {
  auto reader = GraspNetSceneReader::Open(root_, 42);
  ASSERT_TRUE(reader.ok()) << reader.status();
  for (int id : {3, -1, 256}) {
    auto v = reader->ReadView(id);
    ASSERT_FALSE(v.ok());
    EXPECT_EQ(v.status().code(), absl::StatusCode::kOutOfRange);
    EXPECT_EQ(v.status().message(), absl::StrCat(dir_, ": view id ", id, " out of range [0, 3)"));
    EXPECT_FALSE(reader->ReadAnnotation(id).ok());
  }
  auto writer = GraspNetSceneWriter::Create(root_, meta_);
  ASSERT_TRUE(writer.ok());
  absl::Status s = writer->WriteView(3, MakeView(meta_, 0));
  EXPECT_EQ(s.code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(s.message(), HasSubstr("view id 3 out of range [0, 3)"));
}

TEST_F(GraspNetSceneErrorTest, NonRigidCameraPose) {
  std::vector<double> poses;
  for (const SE3& p : meta_.camera_poses) {
    const Mat4d m = p.matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) poses.push_back(m(r, c));
    }
  }
  poses[16 + 0] *= 1.1;  // view 1: scaled rotation column entry
  ASSERT_TRUE(WriteNpy(dir_ + "/camera_poses.npy", poses, {3, 4, 4}).ok());
  const std::string err = OpenError();
  EXPECT_THAT(err, HasSubstr(dir_ + "/camera_poses.npy: view 1: pose rotation is not orthonormal"));

  poses[16 + 0] /= 1.1;
  poses[32 + 12] = 0.5;  // view 2: last row
  ASSERT_TRUE(WriteNpy(dir_ + "/camera_poses.npy", poses, {3, 4, 4}).ok());
  EXPECT_THAT(OpenError(), HasSubstr(dir_ + "/camera_poses.npy: view 2: pose last row"));

  // Float32 round-off is tolerated (and re-orthonormalised).
  std::vector<float> poses32(poses.begin(), poses.end());
  poses32[32 + 12] = 0.0f;
  ASSERT_TRUE(WriteNpy(dir_ + "/camera_poses.npy", poses32, {3, 4, 4}).ok());
  auto r = GraspNetSceneReader::Open(root_, 42);
  ASSERT_TRUE(r.ok()) << r.status();
  const Mat3d R = r->meta().camera_poses[1].R();
  EXPECT_LT((R.transpose() * R - Mat3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT(r->meta().camera_poses[1].MaxAbsDiff(meta_.camera_poses[1]), 1e-6);

  ASSERT_TRUE(WriteNpy(dir_ + "/camera_poses.npy", poses, {3, 16}).ok());
  EXPECT_EQ(OpenError(), dir_ + "/camera_poses.npy: expected shape (*,4,4), found (3,16)");
  ASSERT_TRUE(WriteNpy(dir_ + "/camera_poses.npy", absl::Span<const double>(), {0, 4, 4}).ok());
  EXPECT_THAT(OpenError(), HasSubstr(dir_ + "/camera_poses.npy: holds no camera poses"));

  poses[32 + 12] = 0.0;
  std::vector<double> table(16, 0.0);
  ASSERT_TRUE(WriteNpy(dir_ + "/cam0_wrt_table.npy", table, {4, 4}).ok());
  ASSERT_TRUE(WriteNpy(dir_ + "/camera_poses.npy", poses, {3, 4, 4}).ok());
  EXPECT_THAT(OpenError(), HasSubstr(dir_ + "/cam0_wrt_table.npy: pose last row"));
  fs::remove(dir_ + "/cam0_wrt_table.npy");
  EXPECT_EQ(OpenError(), dir_ + "/cam0_wrt_table.npy: file not found");
}

TEST_F(GraspNetSceneErrorTest, ReadViewNamesTheMissingOrBadFile) {
  auto reader = GraspNetSceneReader::Open(root_, 42);
  ASSERT_TRUE(reader.ok()) << reader.status();
  fs::remove(dir_ + "/annotations/0000.xml");
  auto v = reader->ReadView(0);
  ASSERT_FALSE(v.ok());
  EXPECT_EQ(v.status().message(), dir_ + "/annotations/0000.xml: file not found");
  fs::remove(dir_ + "/label/0000.png");
  v = reader->ReadView(0);
  EXPECT_EQ(v.status().message(), dir_ + "/label/0000.png: file not found");
  ASSERT_TRUE(WriteDepthPng(dir_ + "/depth/0000.png", DepthImage(8, 8, 1, 0.5f)).ok());
  v = reader->ReadView(0);
  EXPECT_EQ(v.status().message(),
            dir_ + "/depth/0000.png: image is 8x8x1, expected 64x48x1 (scene intrinsics)");
}

// The implausible values of issue 11, each refused with the file, field and value.
TEST_F(GraspNetSceneErrorTest, ImplausibleValuesAreRefused) {
  const std::vector<double> k = {50.25, 0, 31.75, 0, 51.5, 23.125, 0, 0, 1};
  auto with_k = [&](int index, double value) {
    std::vector<double> bad = k;
    bad[index] = value;
    EXPECT_TRUE(WriteNpy(dir_ + "/camK.npy", bad, {3, 3}).ok());
    return OpenError();
  };
  EXPECT_THAT(with_k(0, 1e300), HasSubstr("camK.npy: intrinsics fx must be in [0.01, 1e+06] px"));
  EXPECT_THAT(with_k(4, -3), HasSubstr("intrinsics fy must be in [0.01, 1e+06] px, got -3"));
  EXPECT_THAT(with_k(2, 1e300), HasSubstr("intrinsics cx must be in [-32, 96] px"));
  ASSERT_TRUE(WriteNpy(dir_ + "/camK.npy", k, {3, 3}).ok());
  EXPECT_EQ(OpenError(), "OK");
  // A depth image of another size than K's camera: cx = 31.75 lies outside a 10x10 image.
  ASSERT_TRUE(WriteDepthPng(dir_ + "/depth/0000.png", DepthImage(10, 10, 1)).ok());
  EXPECT_THAT(OpenError(), HasSubstr("intrinsics cx must be in [-5, 15] px"));
  ASSERT_TRUE(WriteDepthPng(dir_ + "/depth/0000.png", MakeView(meta_, 0).depth_m).ok());
  // A camera 1e300 m away.
  std::vector<double> table;
  const Mat4d m = meta_.cam0_wrt_table.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) table.push_back(m(r, c));
  }
  table[3] = 1e300;
  ASSERT_TRUE(WriteNpy(dir_ + "/cam0_wrt_table.npy", table, {4, 4}).ok());
  EXPECT_THAT(OpenError(), HasSubstr("cam0_wrt_table.npy: translation (1e+300"));
  table[3] = 0.1;
  ASSERT_TRUE(WriteNpy(dir_ + "/cam0_wrt_table.npy", table, {4, 4}).ok());
  EXPECT_EQ(OpenError(), "OK");
  // object_id_list.txt: empty, repeated.
  const std::string ids = root_ + "/scenes/scene_0042/object_id_list.txt";
  ngf::testing::WriteFileBytes(ids, "\n\n");
  EXPECT_EQ(OpenError(), ids + ": holds no object ids");
  ngf::testing::WriteFileBytes(ids, "3\n0\n3\n");
  EXPECT_EQ(OpenError(), ids + ": line 3: object id 3 repeats");
  // An annotation naming an object the scene does not have, or one object twice.
  ngf::testing::WriteFileBytes(ids, "3\n0\n");
  auto reader = GraspNetSceneReader::Open(root_, 42);
  ASSERT_TRUE(reader.ok()) << reader.status();
  auto ann = reader->ReadAnnotation(0);
  ASSERT_FALSE(ann.ok());
  EXPECT_THAT(ann.status().message(),
              HasSubstr("0000.xml: object 2 has obj_id 57, which object_id_list.txt"));
  ngf::testing::WriteFileBytes(ids, "3\n0\n57\n");
  GraspNetView twice = MakeView(meta_, 0);
  twice.objects[1].object_id = 3;
  ngf::testing::WriteFileBytes(dir_ + "/annotations/0000.xml", FormatAnnotationXml(twice.objects));
  reader = GraspNetSceneReader::Open(root_, 42);
  ASSERT_TRUE(reader.ok()) << reader.status();
  ann = reader->ReadAnnotation(0);
  ASSERT_FALSE(ann.ok());
  EXPECT_THAT(ann.status().message(), HasSubstr("object 1: obj_id 3 appears twice"));
  // Names that would leave the dataset folder, and an empty root.
  auto escape = GraspNetSceneReader::Open(root_, 42, "../../..");
  ASSERT_FALSE(escape.ok());
  EXPECT_THAT(escape.status().message(), HasSubstr("GraspNet camera name"));
  auto empty = GraspNetSceneReader::Open("", 42);
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.status().message(), "GraspNet root folder is empty");
  EXPECT_FALSE(GraspNetSceneWriter::Create("", meta_).ok());
  // A directory where a file belongs.
  fs::remove(dir_ + "/camK.npy");
  fs::create_directory(dir_ + "/camK.npy");
  EXPECT_THAT(OpenError(), HasSubstr("camK.npy: is a directory"));
}

TEST_F(GraspNetSceneErrorTest, WriterValidates) {
  auto writer = GraspNetSceneWriter::Create(root_, meta_);
  ASSERT_TRUE(writer.ok());
  GraspNetView view = MakeView(meta_, 0);
  view.depth_m = DepthImage(10, 10);
  EXPECT_THAT(writer->WriteView(0, view).message(),
              HasSubstr("depth/0000.png: image is 10x10x1, expected 64x48x1"));
  GraspNetSceneMeta bad = meta_;
  bad.camera_poses.clear();
  EXPECT_THAT(GraspNetSceneWriter::Create(root_, bad).status().message(),
              HasSubstr("no camera poses"));
  bad = meta_;
  bad.object_ids[1] = -4;
  EXPECT_THAT(GraspNetSceneWriter::Create(root_, bad).status().message(),
              HasSubstr("object_ids[1] is -4"));
  bad = meta_;
  bad.camera = "a/b";
  EXPECT_FALSE(GraspNetSceneWriter::Create(root_, bad).ok());
  bad = meta_;
  bad.intrinsics.fx = -1;
  EXPECT_THAT(GraspNetSceneWriter::Create(root_, bad).status().message(), HasSubstr("fx"));
  bad = meta_;
  bad.camera_poses[2].R() *= 2.0;
  EXPECT_THAT(GraspNetSceneWriter::Create(root_, bad).status().message(),
              HasSubstr("camera_poses[2]"));
  bad = meta_;
  bad.scene_id = 10000;
  EXPECT_FALSE(GraspNetSceneWriter::Create(root_, bad).ok());
}

TEST(GraspNetAnnotationXmlTest, ParsesGraspNetApiStyle) {
  const std::string xml =
      "<?xml version=\"1.0\" ?>\n"
      "<!-- written by graspnetAPI -->\n"
      "<scene>\n"
      "\t<obj>\n"
      "\t\t<obj_id>0</obj_id>\n"
      "\t\t<obj_name>000.ply</obj_name>\n"
      "\t\t<obj_path>/data/models/000/nontextured.ply</obj_path>\n"
      "\t\t<pos_in_world>0.0319 0.1122 0.5152</pos_in_world>\n"
      "\t\t<ori_in_world>0.7071068 0 0 0.7071068</ori_in_world>\n"
      "\t</obj>\n"
      "  <obj >\n"
      "    <ori_in_world>\n  1 0 0 0\n</ori_in_world>\n"
      "    <pos_in_world> -1e-3   +2 3 </pos_in_world>\n"
      "    <obj_path/>\n"
      "    <obj_id> 17 </obj_id>\n"
      "    <obj_name>a &amp; b &#x41;</obj_name>\n"
      "  </obj>\n"
      "</scene>\n";
  auto objs = ParseAnnotationXml(xml, "0000.xml");
  ASSERT_TRUE(objs.ok()) << objs.status();
  ASSERT_EQ(objs->size(), 2u);
  const GraspNetObjectPose& a = (*objs)[0];
  EXPECT_EQ(a.object_id, 0);
  EXPECT_EQ(a.name, "000.ply");
  EXPECT_EQ(a.path, "/data/models/000/nontextured.ply");
  EXPECT_LT((a.T_C_O.t() - Vec3d(0.0319, 0.1122, 0.5152)).norm(), 1e-15);
  // w x y z = 90° about z: x axis → y axis.
  EXPECT_LT((a.T_C_O.R() * Vec3d::UnitX() - Vec3d::UnitY()).norm(), 1e-6);
  const GraspNetObjectPose& b = (*objs)[1];
  EXPECT_EQ(b.object_id, 17);
  EXPECT_EQ(b.name, "a & b A");
  EXPECT_EQ(b.path, "");
  EXPECT_EQ(b.T_C_O.t(), Vec3d(-1e-3, 2, 3));
  EXPECT_EQ(b.T_C_O.MaxAbsDiff(SE3(Mat3d::Identity(), Vec3d(-1e-3, 2, 3))), 0.0);

  auto empty = ParseAnnotationXml("<scene>\n</scene>", "e.xml");
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
  EXPECT_TRUE(ParseAnnotationXml("<scene/>", "e.xml").ok());
}

TEST(GraspNetAnnotationXmlTest, FormatRoundTrip) {
  const GraspNetSceneMeta meta = MakeMeta();
  const GraspNetView view = MakeView(meta, 1);
  const std::string xml = FormatAnnotationXml(view.objects);
  EXPECT_THAT(xml, HasSubstr("<obj_name>a&amp;b &lt;cup&gt;</obj_name>"));
  EXPECT_THAT(xml, HasSubstr("\t\t<obj_id>57</obj_id>\n"));
  auto back = ParseAnnotationXml(xml, "x");
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->size(), view.objects.size());
  for (size_t k = 0; k < back->size(); ++k) {
    EXPECT_EQ((*back)[k].name, view.objects[k].name);
    EXPECT_LT((*back)[k].T_C_O.MaxAbsDiff(view.objects[k].T_C_O), 1e-9);
  }
}

TEST(GraspNetAnnotationXmlTest, RejectsMalformedNamingFieldAndFile) {
  const std::string head =
      "<scene>\n<obj><obj_id>1</obj_id><pos_in_world>0 0 0</pos_in_world>"
      "<ori_in_world>1 0 0 0</ori_in_world></obj>\n";
  auto err = [](const std::string& xml) {
    auto r = ParseAnnotationXml(xml, "ann/0003.xml");
    return r.ok() ? std::string("OK") : std::string(r.status().message());
  };
  EXPECT_EQ(err(head + "</scene>"), "OK");
  EXPECT_EQ(err(head + "<obj>\n<obj_id>2</obj_id>\n<ori_in_world>1 0 0 0</ori_in_world></obj>"
                       "</scene>"),
            "ann/0003.xml: line 3: object 1: missing field 'pos_in_world'");
  EXPECT_EQ(err("<scene><obj><pos_in_world>0 0 0</pos_in_world><ori_in_world>1 0 0 0"
                "</ori_in_world></obj></scene>"),
            "ann/0003.xml: line 1: object 0: missing field 'obj_id'");
  EXPECT_EQ(err("<scene><obj><obj_id>1</obj_id><pos_in_world>0 0 0</pos_in_world></obj></scene>"),
            "ann/0003.xml: line 1: object 0: missing field 'ori_in_world'");
  EXPECT_EQ(err("<scene><obj><obj_id>x</obj_id><pos_in_world>0 0 0</pos_in_world>"
                "<ori_in_world>1 0 0 0</ori_in_world></obj></scene>"),
            "ann/0003.xml: line 1: object 0: field 'obj_id' must be a non-negative integer, "
            "found 'x'");
  EXPECT_EQ(err("<scene><obj><obj_id>1</obj_id><pos_in_world>0 0</pos_in_world>"
                "<ori_in_world>1 0 0 0</ori_in_world></obj></scene>"),
            "ann/0003.xml: line 1: object 0: field 'pos_in_world' must hold 3 numbers (x y z), "
            "found '0 0'");
  EXPECT_THAT(err("<scene><obj><obj_id>1</obj_id><pos_in_world>0 0 0</pos_in_world>"
                  "<ori_in_world>1 0 0 nan</ori_in_world></obj></scene>"),
              HasSubstr("field 'ori_in_world' must hold 4 numbers"));
  EXPECT_THAT(err("<scene><obj><obj_id>1</obj_id><pos_in_world>0 0 0</pos_in_world>"
                  "<ori_in_world>0 0 0 0</ori_in_world></obj></scene>"),
              HasSubstr("is not a unit quaternion (norm 0; tolerance 0.001)"));
  // A quaternion of norm 2000 used to be normalised silently; one of norm 1 +- 1e-4 (the
  // dataset's 4 digits) is normalised.
  EXPECT_THAT(err("<scene><obj><obj_id>1</obj_id><pos_in_world>0 0 0</pos_in_world>"
                  "<ori_in_world>2000 0 0 0</ori_in_world></obj></scene>"),
              HasSubstr("not a unit quaternion (norm 2000"));
  EXPECT_EQ(err("<scene><obj><obj_id>1</obj_id><pos_in_world>0 0 0</pos_in_world>"
                "<ori_in_world>0.7071 0 0 0.7071</ori_in_world></obj></scene>"),
            "OK");
  EXPECT_THAT(err("<scene><obj><obj_id>1</obj_id><pos_in_world>0 1e9 0</pos_in_world>"
                  "<ori_in_world>1 0 0 0</ori_in_world></obj></scene>"),
              HasSubstr("field 'pos_in_world' value 1e+09 m is beyond +-100 m"));
  EXPECT_THAT(err("<scene><obj><obj_id>1</obj_id><obj_id>2</obj_id></obj></scene>"),
              HasSubstr("duplicate field 'obj_id'"));
  EXPECT_EQ(err("<scene><obj><obj_id>1</obj_ix></obj></scene>"),
            "ann/0003.xml: line 1: malformed XML (XML_ERROR_MISMATCHED_ELEMENT: XMLElement "
            "name=obj_id)");
  EXPECT_EQ(err("<root></root>"),
            "ann/0003.xml: line 1: expected root element <scene>, found <root>");
  EXPECT_EQ(err(head + "<thing/></scene>"),
            "ann/0003.xml: line 3: unexpected element <thing> in <scene>");
  EXPECT_THAT(err(head), HasSubstr("malformed XML (XML_ERROR_PARSING"));  // unclosed
  EXPECT_THAT(err(head + "</scene>trailing"), HasSubstr("line 3: malformed XML"));
  EXPECT_EQ(err(head + "</scene><scene/>"),
            "ann/0003.xml: line 3: a second root element <scene> after <scene>");
  EXPECT_THAT(err("<scene><obj><obj_id>1<b/></obj_id></obj></scene>"),
              HasSubstr("element <obj_id> must hold text only"));
  EXPECT_THAT(err(""), HasSubstr("malformed XML (XML_ERROR_EMPTY_DOCUMENT"));
  EXPECT_THAT(err("<scene><obj><obj_id>1</obj_id><obj_name>&bogus;</obj_name></obj></scene>"),
              HasSubstr("line 1: object 0: field 'obj_name': unknown entity '&bogus;'"));
  EXPECT_THAT(err("<scene><obj><obj_id>1</obj_id><obj_name>&#xd800;</obj_name></obj></scene>"),
              HasSubstr("bad character reference '&#xd800;'"));
}

}  // namespace
}  // namespace ngf::io
