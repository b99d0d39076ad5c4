// ngf map: map views of a simulated scene into a Neural Graspness Field and
// write the mesh, the rendered views and (optionally) the scene state.
#include <iostream>

#include "absl/strings/str_format.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/map_setup.h"
#include "ngf/cli/sim_setup.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/io/file.h"

namespace ngf::cli {

int RunMapCommand(int argc, char** argv) {
  auto fail = [](const absl::Status& st) { return FailCommand("map", st); };
  const absl::StatusOr<Args> parsed = Args::Parse(
      argc, argv, 2,
      MergeFlags({SceneFlags(), MapFlags(), {{"out", StringFlag()}, {"save", StringFlag()}}}));
  if (!parsed.ok()) return fail(parsed.status());
  const Args& args = *parsed;
  if (args.GetBool("help")) {
    std::cout
        << "usage: ngf map [scene flags] [--views LIST | --all | --even N | --walk START:STEPS]\n"
           "               [--out DIR] [--save FILE] [--graspness onnx|gt|geometric|none]\n"
           "               [--graspness-model FILE.onnx] [--graspness-runtime auto|opencv]\n"
           "               [--no-eval]\n"
           "  Maps perception-space views of a simulated scene into a Neural Graspness\n"
           "  Field: by default view 0 and a 10-step random walk on the 9-11 cm ring\n"
           "  (--walk-seed N); --even N takes N views spread evenly over the 256. Prints\n"
           "  per-stage timings per view and the quality against the simulator's truth,\n"
           "  and writes DIR/mesh_graspness.ply, DIR/mesh_rgb.ply and the rendered\n"
           "  depth/colour/graspness PNGs of the mapped views (default DIR ngf_map_out).\n"
           "  --graspness onnx (default): the graspness network on the sensor depth, the\n"
           "  shipped models/graspness_fcn.onnx or --graspness-model FILE (same contract,\n"
           "  docs/GRASPNESS.md), run by ngf's kernels when it is the shipped\n"
           "  architecture (--graspness-runtime opencv: always OpenCV DNN); gt: the\n"
           "  simulator's labels (computed once and cached, --cache DIR); geometric: the\n"
           "  weight-free geometric model; none: geometry and colour only. onnx and\n"
           "  geometric are scored against the labels unless\n"
           "  --no-eval.\n"
           "  Mapper: --iterations-first N (100), --iterations N (50 per phase),\n"
           "  --rays N (1000), --stratified N (32), --surface N (8 near-surface\n"
           "  samples per ray), --beta-init B (10), --alpha spacing|eslam (spacing),\n"
           "  --backward-skip F (0.05), --sdf-center W (20000), --sdf-tail W (10),\n"
           "  --free-space W (5), --mapper-seed N, --threads N, --voxel M (0.005).\n"
           "  --rendered-graspness: the model runs on the field's rendered depth of each\n"
           "  view after phase A (the released ActiveNGF code), not on the sensor depth.\n"
           "  Sensor: --downsample F (default 2), --no-noise, --sensor-seed N.\n"
           "  Evaluation: --eval-downsample F (default 4) of the 1280x720 camera.\n";
    return 0;
  }
  // The outputs are checked before the mapping work, not after it.
  const std::string out = args.GetString("out", "ngf_map_out");
  if (auto st = io::EnsureDirectory(out); !st.ok()) return fail(Annotate(st, "--out"));
  if (args.Has("save")) {
    if (auto st = io::CheckOutputFile(args.GetString("save", "")); !st.ok()) {
      return fail(Annotate(st, "--save"));
    }
  }
  Timer total;
  auto in = MapInputsFromArgs(args, {0, 10});
  if (!in.ok()) return fail(in.status());
  auto session = RunMapping("map", args, *in, std::cout);
  if (!session.ok()) return fail(session.status());
  const std::unique_ptr<scene::Scene>& scene = session->scene;
  const scene::SceneMemory mem = scene->memory();
  std::cout << absl::StrFormat(
      "  memory: planes %.1f MB, Adam ≤ %.1f MB, keyframes %.1f MB, mesh %.1f MB, folded geometry "
      "%.1f MB\n",
      mem.planes / 1e6, mem.adam / 1e6, mem.keyframes / 1e6, mem.mesh / 1e6, mem.folded / 1e6);
  if (auto st = WriteMappingOutputs(out, *scene, in->views, session->result); !st.ok())
    return fail(st);
  if (args.Has("save")) {
    const std::string path = args.GetString("save", "scene.ngfscene");
    if (auto st = scene->Save(path); !st.ok()) return fail(st);
    std::cout << "  scene state -> " << path << "\n";
  }
  std::cout << absl::StrFormat("ngf map: done in %.1f s, outputs in %s/\n", total.ElapsedSeconds(),
                               out);
  return 0;
}

}  // namespace ngf::cli
