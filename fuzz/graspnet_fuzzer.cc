// libFuzzer target: a GraspNet-1Billion scene folder (io::GraspNetSceneReader). The input is
// framed (fuzz_util.h) into the folder's files, in fuzz::kGraspNetFolderFiles order; a part that is
// missing removes its file. An opened scene must have valid intrinsics and poses.
#include <cstdlib>
#include <filesystem>
#include <string>

#include "fuzz_util.h"
#include "ngf/io/graspnet_scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ngf;
  const std::string root = fuzz::ScratchDir() + "/graspnet";
  const std::string cam = io::GraspNetCameraDir(root, 0, "realsense");
  static const bool made = [&] {
    for (const char* sub : {"annotations", "depth", "rgb", "label"}) {
      std::filesystem::create_directories(cam + "/" + sub);
    }
    return true;
  }();
  (void)made;
  const auto& files = fuzz::kGraspNetFolderFiles;
  const auto parts = fuzz::SplitFrames(data, size, files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string path = cam + "/" + files[i];
    if (i < parts.size()) {
      fuzz::WriteScratchFile(path, parts[i]);
    } else {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  }
  auto reader = io::GraspNetSceneReader::Open(root, 0);
  if (!reader.ok()) return 0;
  const io::GraspNetSceneMeta& meta = reader->meta();
  if (!meta.intrinsics.Validate().ok() || meta.num_views() < 1 || meta.object_ids.empty()) {
    std::abort();
  }
  for (int v = 0; v < meta.num_views(); ++v) {
    if (!meta.T_W_C(v).matrix().allFinite()) std::abort();
  }
  (void)reader->ReadAnnotation(0);
  if (reader->HasView(0)) {
    auto view = reader->ReadView(0);
    if (view.ok() && view->depth_m.width() != meta.intrinsics.width) std::abort();
  }
  return 0;
}
