// ngf demo: the README's first command. Today: a simulated test-seen scene,
// three RGB-D views rendered with the RealSense model, PNGs and the scene PLY
// written, timings printed. Later issues extend it to the full active loop.
#include <filesystem>
#include <iostream>

#include "absl/strings/str_format.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/sim_setup.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/io/image_io.h"
#include "ngf/io/ply.h"
#include "ngf/sim/perception_space.h"

namespace ngf::cli {

int RunDemoCommand(int argc, char** argv) {
  const Args args = Args::Parse(argc, argv, 2, {"help", "no-noise"});
  if (args.GetBool("help")) {
    std::cout << "usage: ngf demo [--out DIR] [--scene ID] [--seed N] [--views 0,128,200]\n"
                 "  Generates a simulated test-seen scene, renders RGB-D views, writes\n"
                 "  depth/colour/label PNGs and the scene PLY to DIR (default ngf_demo_out).\n";
    return 0;
  }
  const std::set<std::string> known = {"out",   "scene",      "seed",     "split", "objects",
                                       "views", "downsample", "no-noise", "help",  "sensor-seed"};
  if (auto st = args.CheckKnown(known); !st.ok()) {
    std::cerr << "ngf demo: " << st.message() << "\n";
    return 2;
  }
  auto fail = [](const absl::Status& st) {
    std::cerr << "ngf demo: " << st.message() << "\n";
    return 1;
  };
  Timer total;
  auto setup = SetUpScene(args);
  if (!setup.ok()) return fail(setup.status());
  auto cfg = SensorConfigFromArgs(args);
  if (!cfg.ok()) return fail(cfg.status());
  auto views = args.GetIntList("views", {0, 128, 200});
  if (!views.ok()) return fail(views.status());
  auto space = sim::PerceptionSpace::Create();
  if (!space.ok()) return fail(space.status());
  const std::string out = args.GetString("out", "ngf_demo_out");
  std::filesystem::create_directories(out);

  const auto& sc = setup->scene;
  std::cout << absl::StrFormat("ngf demo: scene %d (%s objects), %d objects placed in %.3f s\n",
                               sc.scene_id, sim::SplitName(sc.split), sc.objects.size(),
                               setup->generate_s);
  for (const auto& o : sc.objects) {
    auto info = setup->library->Info(o.object_id);
    std::cout << absl::StrFormat("  object %2d %-22s at [%+.3f %+.3f %+.3f] m\n", o.object_id,
                                 info.ok() ? (*info)->name : "?", o.T_W_O.t().x(), o.T_W_O.t().y(),
                                 o.T_W_O.t().z());
  }
  const sim::RgbdSensor sensor(*cfg);
  for (int v : *views) {
    auto pose = space->Pose(v);
    if (!pose.ok()) return fail(pose.status());
    Timer t;
    auto frame = sensor.Render(*setup->world, *pose, v);
    if (!frame.ok()) return fail(frame.status());
    const double render_ms = t.ElapsedMs();
    size_t valid = 0, object_px = 0;
    for (size_t i = 0; i < frame->depth_m.num_pixels(); ++i) {
      valid += frame->depth_m.data()[i] > 0;
      object_px += frame->label.data()[i] > 0;
    }
    const std::string stem = absl::StrFormat("%s/view_%04d", out, v);
    for (auto st : {io::WriteDepthPng(stem + "_depth.png", frame->depth_m),
                    io::WriteColorPng(stem + "_rgb.png", frame->rgb),
                    io::WriteLabelPng(stem + "_label.png", frame->label)}) {
      if (!st.ok()) return fail(st);
    }
    std::cout << absl::StrFormat(
        "  view %3d: %dx%d RGB-D in %6.1f ms, %.1f%% valid depth, %.1f%% object pixels\n", v,
        cfg->intrinsics.width, cfg->intrinsics.height, render_ms,
        100.0 * valid / frame->depth_m.num_pixels(),
        100.0 * object_px / frame->depth_m.num_pixels());
  }
  Timer ply_t;
  const std::string ply = out + "/scene.ply";
  if (auto st = io::WritePly(ply, setup->world->SceneMesh(true)); !st.ok()) return fail(st);
  std::cout << absl::StrFormat("  scene mesh -> %s (%.1f ms)\n", ply, ply_t.ElapsedMs());
  std::cout << absl::StrFormat("ngf demo: done in %.2f s, outputs in %s/\n", total.ElapsedSeconds(),
                               out);
  return 0;
}

}  // namespace ngf::cli
