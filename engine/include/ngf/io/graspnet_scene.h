// GraspNet-1Billion scene folders, read and written in the dataset's layout:
//
//   <root>/scenes/scene_XXXX/object_id_list.txt        one 0-based object id per line
//   <root>/scenes/scene_XXXX/<camera>/camK.npy          (3,3) float64 intrinsics
//   <root>/scenes/scene_XXXX/<camera>/camera_poses.npy  (256,4,4) float64, T_C0_Ci
//   <root>/scenes/scene_XXXX/<camera>/cam0_wrt_table.npy (4,4) float64, T_W_C0
//   <root>/scenes/scene_XXXX/<camera>/{rgb,depth,label}/NNNN.png
//   <root>/scenes/scene_XXXX/<camera>/annotations/NNNN.xml  object poses T_Ci_O
//
// W is the table frame; the camera pose of view i in W is
// T_W_Ci = cam0_wrt_table · camera_poses[i] (reference/graspnet.md §1.4).
// The reader is the one a user with the real dataset points at (camera
// "realsense" or "kinect"); the writer exports simulated scenes identically.
// meta/*.mat and rect/ are not written (nothing in ngf reads them).
//
// Annotation XML follows graspnetAPI's xmlhandler: <scene><obj> with obj_id,
// obj_name, obj_path, pos_in_world "x y z" (m), ori_in_world "w x y z"
// (quaternion). The writer prints 12 significant digits (the dataset uses 4),
// so write → read round-trips poses to 1e-9. The XML is parsed by tinyxml2
// (entities decoded here: the five standard ones and character references;
// any other is an error); the schema is checked on its tree: one <scene> root
// of <obj> elements (at most 1000) whose fields hold text only, no field
// twice; obj_id, pos_in_world and ori_in_world are required (the error names
// the field, the object index, the line and the source), obj_name and obj_path
// may be missing. Positions must be within ±100 m and quaternions of unit norm
// to 1e-3 (then normalised); a quaternion of norm 2000 is an error.
//
// Reading validates what it reads (every file through ngf/io/file.h: regular
// files only, size-limited): camK.npy must be (3,3) float64 or float32 with
// K = [[fx,0,cx],[0,fy,cy],[0,0,1]] and values a camera can have
// (CameraIntrinsics::Validate against the image size); camera_poses.npy (N,4,4)
// and cam0_wrt_table.npy (4,4) must be rigid (SE3::FromMatrix, tolerance
// 1e-5; rotations are then re-orthonormalised) with translations within
// ±100 m; object_id_list.txt must list 1–1000 distinct ids; an annotation may
// name only objects of that list, each once. Errors name the file and the
// view. The image size is read from the first existing depth PNG (1280x720 if
// none); every image of a view read must have that size. The root must not
// be empty and the camera name is a path component (no "/" or "..").
#ifndef NGF_IO_GRASPNET_SCENE_H_
#define NGF_IO_GRASPNET_SCENE_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "ngf/core/image.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/se3.h"

namespace ngf::io {

struct GraspNetObjectPose {
  int object_id = -1;  // 0-based GraspNet / library object id
  std::string name;    // obj_name
  std::string path;    // obj_path (informational)
  SE3 T_C_O;           // object → this view's camera
};

struct GraspNetSceneMeta {
  int scene_id = 0;                  // 0..9999 (folder scene_XXXX)
  std::string camera = "realsense";  // sub-folder name
  CameraIntrinsics intrinsics;       // from camK.npy; size from the images (1280×720 default)
  std::vector<SE3> camera_poses;     // T_C0_Ci, one per view (256 in the dataset)
  SE3 cam0_wrt_table;                // T_W_C0
  std::vector<int> object_ids;       // object_id_list.txt order

  int num_views() const { return static_cast<int>(camera_poses.size()); }
  SE3 T_W_C(int view) const { return cam0_wrt_table * camera_poses.at(view); }
};

struct GraspNetView {
  ColorImage rgb;
  DepthImage depth_m;
  LabelImage label;
  std::vector<GraspNetObjectPose> objects;
};

// "scenes/scene_0100/realsense" relative to the root.
std::string GraspNetCameraDir(const std::string& root, int scene_id, const std::string& camera);

std::string FormatAnnotationXml(const std::vector<GraspNetObjectPose>& objects);
// `what` names the source in errors (file path).
absl::StatusOr<std::vector<GraspNetObjectPose>> ParseAnnotationXml(std::string_view xml,
                                                                   const std::string& what);

class GraspNetSceneReader {
 public:
  // Reads the scene-level files; errors name the missing or malformed file and field.
  static absl::StatusOr<GraspNetSceneReader> Open(const std::string& root, int scene_id,
                                                  const std::string& camera = "realsense");
  const GraspNetSceneMeta& meta() const { return meta_; }
  // Reads rgb, depth, label and annotation of view `ann_id` (0-based).
  absl::StatusOr<GraspNetView> ReadView(int ann_id) const;
  absl::StatusOr<std::vector<GraspNetObjectPose>> ReadAnnotation(int ann_id) const;
  // True when the depth PNG of `ann_id` exists (exports may hold a subset of views).
  bool HasView(int ann_id) const;

 private:
  std::string dir_;
  GraspNetSceneMeta meta_;
};

class GraspNetSceneWriter {
 public:
  // Creates the folders and writes camK, camera_poses, cam0_wrt_table and
  // object_id_list.txt. Validates the meta (intrinsics, ≥ 1 pose, ids ≥ 0).
  static absl::StatusOr<GraspNetSceneWriter> Create(const std::string& root,
                                                    const GraspNetSceneMeta& meta);
  // Writes rgb/depth/label PNGs and the annotation XML of view `ann_id`.
  // Image sizes must equal the meta intrinsics.
  absl::Status WriteView(int ann_id, const GraspNetView& view) const;
  // Writes only the annotation XML of view `ann_id` (the object poses).
  absl::Status WriteAnnotation(int ann_id, const std::vector<GraspNetObjectPose>& objects) const;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  GraspNetSceneMeta meta_;
};

}  // namespace ngf::io

#endif  // NGF_IO_GRASPNET_SCENE_H_
