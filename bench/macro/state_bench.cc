// `ngf bench state` (issue 14): the scene state file the server's --state-dir snapshots write.
// Workload: simulated test-seen scene 100, --views N (default 4, --quick 2) views 1280×720 of
// the D435 (poses 0, 3, 6, …, as `ngf bench server`) observed by a default scene with the
// shipped ONNX graspness model. Reports the state's size beside the raw size of what it holds
// (keyframes, plane values, Adam moments, decoders) and how many plane texels still hold their
// seeded initial values with zero moments (what the sparse field encoding leaves out); after
// each Observe, the snapshot a server takes: Scene::Capture (under the scene's reader lock) and
// SceneSnapshot::Encode (after it: the new keyframe's PNGs; the older ones' are cached), the
// last view's reported; Scene::Serialize with nothing new (median of --repeats, default 5); the
// median time of Scene::Parse (PNG decoding and the mesh refresh included); one Scene::Save with
// fsync; and checks that the parsed scene serialises to the same bytes.
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <ostream>
#include <vector>

#include "absl/strings/str_format.h"
#include "ngf/bench/bench.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/field/seeded_planes.h"
#include "ngf/field/sparse_adam.h"
#include "ngf/graspness/onnx_model.h"
#include "ngf/scene/scene.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"

namespace ngf::bench {
namespace {

struct RawSizes {
  double keyframes = 0, planes = 0, moments = 0, decoders = 0;
  int64_t texels = 0, pristine_texels = 0;  // pristine: seeded value, zero moments
};

// What the state holds, uncompressed, and the texels still at their seeded values.
RawSizes MeasureRaw(const scene::Scene& scene) {
  RawSizes s;
  for (const mapping::Keyframe& kf : scene.mapper().keyframes()) s.keyframes += kf.bytes();
  const field::NeuralGraspnessField& f = scene.mapper().field();
  const field::AdamState& adam = scene.mapper().adam().state();
  const int c = f.config().channels;
  for (int b = 0; b < field::kNumBranches; ++b) {
    const auto p = f.planes(b).data();
    const std::shared_ptr<const field::FeaturePlanes> seeded = field::SeededPlanes(f.config(), b);
    const auto p0 = seeded->data();
    const auto m = adam.plane_m(b), v = adam.plane_v(b);
    s.planes += 4.0 * p.size();
    s.moments += 8.0 * p.size() + 8.0 * f.decoder(b).num_params();
    s.decoders += 4.0 * f.decoder(b).num_params();
    for (size_t t = 0; t < p.size(); t += c) {
      bool pristine = std::memcmp(&p[t], &p0[t], c * sizeof(float)) == 0;
      for (int k = 0; pristine && k < c; ++k) pristine = m[t + k] == 0 && v[t + k] == 0;
      ++s.texels;
      s.pristine_texels += pristine;
    }
  }
  return s;
}

std::string Mb(double bytes) { return Fixed(bytes / 1e6, 1); }

}  // namespace

absl::Status RunStateBench(const BenchOptions& options, std::ostream& out) {
  NGF_ASSIGN_OR_RETURN(const int views,
                       NumberFlag<int>(options, "views", options.quick ? 2 : 4, 1, 20));
  NGF_ASSIGN_OR_RETURN(const int repeats,
                       NumberFlag<int>(options, "repeats", options.quick ? 2 : 5, 1, 100));
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(options.objects_dir));
  NGF_ASSIGN_OR_RETURN(const sim::SimScene sim_scene, sim::GenerateScene(*library, 100, 0));
  NGF_ASSIGN_OR_RETURN(auto world, sim::SimWorld::Create(library, sim_scene));
  NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const graspness::GraspnessModel> model,
                       graspness::OnnxGraspnessModel::Load(graspness::DefaultGraspnessModelPath()));
  NGF_ASSIGN_OR_RETURN(auto scene, scene::Scene::Create(scene::SceneConfig{}, model));
  const sim::RgbdSensor camera(sim::SensorConfig{});  // the D435 at 1280x720
  // A snapshot after every Observe, as the server's --state-dir takes them: each encodes the
  // new keyframe (the older ones' encodings are cached) and the field.
  double capture_ms = 0, encode_ms = 0;
  std::string bytes;
  for (int v = 0; v < views; ++v) {
    NGF_ASSIGN_OR_RETURN(RgbdFrame frame, camera.Render(*world, space.pose(v * 3), v));
    NGF_RETURN_IF_ERROR(scene->Observe(frame).status());
    Timer t;
    NGF_ASSIGN_OR_RETURN(const scene::SceneSnapshot snap, scene->Capture());
    capture_ms = t.ElapsedMs();
    Timer e;
    NGF_ASSIGN_OR_RETURN(bytes, snap.Encode());
    encode_ms = e.ElapsedMs();
    out << absl::StrFormat(
        "state: view %d observed, snapshot %.1f MB: capture %.1f ms (under a server's lock), "
        "encode %.1f ms (%d new keyframe)\n",
        v + 1, bytes.size() / 1e6, capture_ms, encode_ms, snap.keyframes_to_encode());
  }

  const RawSizes raw = MeasureRaw(*scene);
  std::vector<double> serialize_ms, parse_ms;
  for (int r = 0; r < repeats; ++r) {
    Timer t;
    NGF_ASSIGN_OR_RETURN(bytes, scene->Serialize());
    serialize_ms.push_back(t.ElapsedMs());
  }
  std::unique_ptr<scene::Scene> parsed;
  for (int r = 0; r < repeats; ++r) {
    Timer t;
    NGF_ASSIGN_OR_RETURN(parsed, scene::Scene::Parse(bytes, "the snapshot", model));
    parse_ms.push_back(t.ElapsedMs());
  }
  NGF_ASSIGN_OR_RETURN(const std::string again, parsed->Serialize());
  if (again != bytes) return absl::InternalError("the parsed scene serialises to other bytes");

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / absl::StrCat("ngf_state_bench_", getpid());
  std::filesystem::create_directories(dir);
  Timer save;
  const absl::Status saved = scene->Save((dir / "scene.ngfscene").string());
  const double save_ms = save.ElapsedMs();
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  NGF_RETURN_IF_ERROR(saved);

  const double dense = raw.keyframes + raw.planes + raw.moments + raw.decoders;
  out << absl::StrFormat(
      "state: raw %s MB = keyframes %s + planes %s + moments %s + decoders %s; %.1f %% of %d "
      "texels pristine\n",
      Mb(dense), Mb(raw.keyframes), Mb(raw.planes), Mb(raw.moments), Mb(raw.decoders),
      100.0 * raw.pristine_texels / raw.texels, raw.texels);
  PrintResult(out, "state",
              {{"views", absl::StrCat(views)},
               {"state_mb", Mb(bytes.size())},
               {"raw_mb", Mb(dense)},
               {"ratio", Fixed(bytes.size() / dense, 3)},
               {"pristine_texels", Fixed(static_cast<double>(raw.pristine_texels) / raw.texels)},
               {"capture_ms", Fixed(capture_ms, 1)},
               {"encode_ms", Fixed(encode_ms, 1)},
               {"serialize_ms", Fixed(Median(serialize_ms), 1)},
               {"parse_ms", Fixed(Median(parse_ms), 1)},
               {"save_ms", Fixed(save_ms, 1)},
               {"repeats", absl::StrCat(repeats)}});
  return absl::OkStatus();
}

}  // namespace ngf::bench
