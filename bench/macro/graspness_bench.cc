// `ngf bench graspness` (issue 12): the view-graspness models' speed and quality.
//
// --model FILE.onnx and --objectness T evaluate another network or objectness threshold.
// Speed: Predict (input preparation + network + masking) on sensor frames of simulated scene 100
// at 160×90 (planning) and 320×180 (mapping), and 640×360 (mapping's default sensor, which the
// ONNX model decimates to its 320-wide working resolution), for the ONNX model on its default
// runtime (ngf's kernels for the shipped network) and on OpenCV DNN (`onnx_opencv`), and the
// geometric model, in turns; 8 views each, every view --repeats times (default 5), median per
// resolution.
//
// Quality (with --data DIR[,DIR...], folders written by `ngf dataset`): per test split (scene
// ids 100–129 seen, 130–159 similar, 160–189 novel; train scenes are skipped), over every pixel
// with depth of every view: MAE against the normalised ground truth and AUROC with the ground
// truth > 0.1 as the positive class, for the ONNX model, the geometric model and the best
// constant (the median of the ground truth: the constant with the lowest MAE; its AUROC is 0.5).
// The frames are rebuilt from the dataset's depth channel, T_W_C and camK, so every model sees
// the sensor depth the network was validated on.
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "ngf/bench/bench.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/eval/auroc.h"
#include "ngf/graspness/geometric_model.h"
#include "ngf/graspness/model_input.h"
#include "ngf/graspness/onnx_model.h"
#include "ngf/io/npy.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/scene_generator.h"
#include "ngf/sim/sim_world.h"

namespace ngf::bench {
namespace {

constexpr float kPositiveThreshold = 0.1f;

struct NamedModel {
  std::string name;
  std::shared_ptr<const graspness::GraspnessModel> model;
};

// The ONNX model (--model FILE, default the shipped one; --objectness T its objectness
// threshold) on its default runtime, the same on OpenCV DNN (its runtime's reference, timed
// only: kOpenCvReference) and the geometric model.
constexpr const char* kOpenCvReference = "onnx_opencv";
absl::StatusOr<std::vector<NamedModel>> Models(const BenchOptions& o) {
  std::vector<NamedModel> models;
  graspness::OnnxGraspnessConfig config;
  NGF_ASSIGN_OR_RETURN(config.objectness_threshold,
                       NumberFlag<double>(o, "objectness", config.objectness_threshold, 0.0, 1.0));
  auto model = o.extra.find("model");
  const std::string path =
      model == o.extra.end() ? graspness::DefaultGraspnessModelPath() : model->second;
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const graspness::GraspnessModel> onnx,
                       graspness::OnnxGraspnessModel::Load(path, config));
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const graspness::GraspnessModel> geometric,
                       graspness::GeometricGraspnessModel::Create());
  models.push_back({"onnx", onnx});
  config.runtime = graspness::GraspnessRuntime::kOpenCv;
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const graspness::GraspnessModel> reference,
                       graspness::OnnxGraspnessModel::Load(path, config));
  models.push_back({kOpenCvReference, reference});
  models.push_back({"geometric", geometric});
  return models;
}

// The ONNX networks alone (OnnxGraspnessModel::Run on prepared planes, cropped to multiples of
// 4), without the input preparation and masking Predict adds; frames wider than 320 are skipped
// (Predict decimates them).
absl::Status TimeNetworks(const std::vector<NamedModel>& models,
                          const std::vector<RgbdFrame>& frames, int repeats, std::ostream& out) {
  const int w = frames[0].depth_m.width() / 4 * 4, h = frames[0].depth_m.height() / 4 * 4;
  if (frames[0].depth_m.width() > 320) return absl::OkStatus();
  std::vector<std::vector<float>> inputs;
  for (const RgbdFrame& f : frames) {
    NGF_ASSIGN_OR_RETURN(const std::vector<float> planes, graspness::PrepareGraspnessInput(f));
    const int fw = f.depth_m.width(), fh = f.depth_m.height();
    std::vector<float> cropped(static_cast<size_t>(graspness::kGraspnessInputChannels) * w * h);
    for (int c = 0; c < graspness::kGraspnessInputChannels; ++c) {
      for (int v = 0; v < h; ++v) {
        std::copy_n(planes.data() + (static_cast<size_t>(c) * fh + v) * fw, w,
                    cropped.data() + (static_cast<size_t>(c) * h + v) * w);
      }
    }
    inputs.push_back(std::move(cropped));
  }
  std::vector<const graspness::OnnxGraspnessModel*> nets;
  for (const NamedModel& m : models) {
    if (auto* n = dynamic_cast<const graspness::OnnxGraspnessModel*>(m.model.get())) {
      nets.push_back(n);
    }
  }
  std::vector<std::vector<double>> ms(nets.size());
  for (int r = 0; r < repeats; ++r) {
    for (size_t i = 0; i < nets.size(); ++i) {
      for (const std::vector<float>& in : inputs) {
        Timer t;
        NGF_RETURN_IF_ERROR(nets[i]->Run(in, w, h).status());
        ms[i].push_back(t.ElapsedMs());
      }
    }
  }
  for (size_t i = 0; i < nets.size(); ++i) {
    PrintResult(out, "graspness-network",
                {{"runtime", nets[i]->runtime()},
                 {"resolution", absl::StrFormat("%dx%d", w, h)},
                 {"median_ms", Fixed(Median(ms[i]), 2)},
                 {"runs", std::to_string(ms[i].size())}});
  }
  if (nets.size() == 2) {
    PrintResult(out, "graspness-network-ratio",
                {{"resolution", absl::StrFormat("%dx%d", w, h)},
                 {"opencv_over_ngf", Fixed(Median(ms[1]) / Median(ms[0]), 2)}});
  }
  return absl::OkStatus();
}

absl::Status TimeModels(const BenchOptions& o, const std::vector<NamedModel>& models,
                        std::ostream& out) {
  NGF_ASSIGN_OR_RETURN(const int repeats, NumberFlag<int>(o, "repeats", o.quick ? 2 : 5, 1, 1000));
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(o.objects_dir));
  NGF_ASSIGN_OR_RETURN(const sim::SimScene scene, sim::GenerateScene(*library, 100, 0));
  NGF_ASSIGN_OR_RETURN(auto world, sim::SimWorld::Create(library, scene));
  NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
  for (int downsample : {8, 4, 2}) {
    sim::SensorConfig sensor;
    NGF_ASSIGN_OR_RETURN(sensor.intrinsics, sensor.intrinsics.Downsampled(downsample));
    const sim::RgbdSensor camera(sensor);
    std::vector<RgbdFrame> frames;
    for (int v = 0; v < 8; ++v) {
      NGF_ASSIGN_OR_RETURN(RgbdFrame f, camera.Render(*world, space.pose(v * 32), v));
      frames.push_back(std::move(f));
    }
    // Models in turns within each repeat, so a slower stretch of the machine hits them alike.
    std::vector<std::vector<double>> ms(models.size());
    for (const NamedModel& m : models) {
      NGF_RETURN_IF_ERROR(m.model->Predict(frames[0]).status());  // warm-up (network planning)
    }
    for (int r = 0; r < repeats; ++r) {
      for (size_t i = 0; i < models.size(); ++i) {
        for (const RgbdFrame& f : frames) {
          Timer t;
          NGF_RETURN_IF_ERROR(models[i].model->Predict(f).status());
          ms[i].push_back(t.ElapsedMs());
        }
      }
    }
    for (size_t i = 0; i < models.size(); ++i) {
      const NamedModel& m = models[i];
      const auto* onnx = dynamic_cast<const graspness::OnnxGraspnessModel*>(m.model.get());
      PrintResult(out, "graspness",
                  {{"model", m.name},
                   {"runtime", onnx != nullptr ? onnx->runtime() : "-"},
                   {"resolution",
                    absl::StrFormat("%dx%d", sensor.intrinsics.width, sensor.intrinsics.height)},
                   {"median_ms", Fixed(Median(ms[i]), 2)},
                   {"views", std::to_string(ms[i].size())}});
    }
    NGF_RETURN_IF_ERROR(TimeNetworks(models, frames, repeats, out));
  }
  return absl::OkStatus();
}

// Per split and model: absolute errors summed, scores and labels for the AUROC.
struct SplitMetrics {
  double abs_error = 0;
  std::vector<float> scores;
  std::vector<uint8_t> positive;
  std::vector<float> truth;  // for the constant baseline
};

// A float32 NPY file of `shape` (−1: any extent); `got` receives its actual shape.
absl::StatusOr<std::vector<float>> Floats(const std::string& path,
                                          const std::vector<int64_t>& shape,
                                          std::vector<size_t>* got = nullptr) {
  NGF_ASSIGN_OR_RETURN(const io::NpyArray a, io::ReadNpy(path));
  NGF_RETURN_IF_ERROR(a.Expect(io::NpyDtype::kFloat32, shape, path));
  if (got != nullptr) *got = a.shape;
  std::vector<float> v(a.num_elements());
  std::memcpy(v.data(), a.bytes.data(), v.size() * sizeof(float));
  return v;
}

// Adds one scene folder's views to `metrics[model]`.
absl::Status AddScene(const std::string& dir, const std::vector<NamedModel>& models,
                      std::map<std::string, SplitMetrics>* metrics) {
  NGF_ASSIGN_OR_RETURN(const io::NpyArray poses, io::ReadNpy(dir + "/T_W_C.npy"));
  NGF_RETURN_IF_ERROR(poses.Expect(io::NpyDtype::kFloat64, {-1, 4, 4}, dir + "/T_W_C.npy"));
  NGF_ASSIGN_OR_RETURN(const io::NpyArray camK, io::ReadNpy(dir + "/camK.npy"));
  NGF_RETURN_IF_ERROR(camK.Expect(io::NpyDtype::kFloat64, {3, 3}, dir + "/camK.npy"));
  const int64_t views = static_cast<int64_t>(poses.shape[0]);
  std::vector<size_t> shape;
  NGF_ASSIGN_OR_RETURN(const std::vector<float> truth,
                       Floats(dir + "/graspness.npy", {views, -1, -1}, &shape));
  const int h = static_cast<int>(shape[1]), w = static_cast<int>(shape[2]);
  NGF_ASSIGN_OR_RETURN(const std::vector<float> inputs,
                       Floats(dir + "/inputs.npy", {views, 5, h, w}));
  const std::vector<double> K = camK.ToDouble(), T = poses.ToDouble();
  const size_t n = static_cast<size_t>(w) * h;
  for (int64_t v = 0; v < views; ++v) {
    RgbdFrame f;
    f.intrinsics = CameraIntrinsics{w, h, K[0], K[4], K[2], K[5]};
    const Mat4d m = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(&T[v * 16]);
    absl::StatusOr<SE3> pose = SE3::FromMatrix(m, 1e-4);
    if (!pose.ok()) return Annotate(pose.status(), absl::StrCat(dir, "/T_W_C.npy view ", v));
    f.T_W_C = *pose;
    f.depth_m = DepthImage(w, h, 1, 0.0f);
    std::copy_n(inputs.data() + static_cast<size_t>(v) * 5 * n, n, f.depth_m.data());
    const float* gt = truth.data() + static_cast<size_t>(v) * n;
    for (const NamedModel& m : models) {
      NGF_ASSIGN_OR_RETURN(const FloatImage g, m.model->Predict(f));
      SplitMetrics& s = (*metrics)[m.name];
      for (size_t i = 0; i < n; ++i) {
        if (!(f.depth_m.data()[i] > 0)) continue;
        s.abs_error += std::abs(g.data()[i] - gt[i]);
        s.scores.push_back(g.data()[i]);
        s.positive.push_back(gt[i] > kPositiveThreshold);
        if (&m == &models.front()) s.truth.push_back(gt[i]);
      }
    }
  }
  return absl::OkStatus();
}

absl::Status MeasureQuality(const BenchOptions& o, const std::vector<NamedModel>& models,
                            std::ostream& out) {
  // split → model → metrics
  std::map<std::string, std::map<std::string, SplitMetrics>> splits;
  for (absl::string_view root : absl::StrSplit(o.extra.at("data"), ',')) {
    std::vector<std::filesystem::path> scenes;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(std::string(root), ec)) {
      if (e.path().filename().string().rfind("scene_", 0) == 0 &&
          std::filesystem::exists(e.path() / "done")) {
        scenes.push_back(e.path());
      }
    }
    if (ec) return InvalidArgument("--data: cannot list '", root, "': ", ec.message());
    std::sort(scenes.begin(), scenes.end());
    for (const auto& dir : scenes) {
      int id = 0;
      if (!absl::SimpleAtoi(dir.filename().string().substr(6), &id)) continue;
      absl::StatusOr<std::string> split = sim::ScenePartition(id);
      if (!split.ok() || *split == "train") continue;
      NGF_RETURN_IF_ERROR(AddScene(dir.string(), models, &splits[*split]));
      out << "  " << dir.string() << " (" << *split << ")\n";
    }
  }
  for (auto& [split, by_model] : splits) {
    if (by_model.empty() || by_model.at(models.front().name).truth.empty()) {
      out << "  " << split << ": no pixels with depth, skipped\n";
      continue;
    }
    const std::vector<float>& all_truth = by_model.at(models.front().name).truth;
    std::vector<float> truth = all_truth;
    const size_t pixels = truth.size();
    for (auto& [name, m] : by_model) {
      PrintResult(out, "graspness-quality",
                  {{"split", split},
                   {"model", name},
                   {"mae", Fixed(m.abs_error / pixels, 4)},
                   {"auroc", Fixed(eval::Auroc(m.scores, m.positive), 4)},
                   {"pixels", std::to_string(pixels)}});
    }
    std::nth_element(truth.begin(), truth.begin() + pixels / 2, truth.end());
    const float c = truth[pixels / 2];
    double err = 0;
    for (float g : all_truth) err += std::abs(g - c);
    PrintResult(out, "graspness-quality",
                {{"split", split},
                 {"model", "constant"},
                 {"value", Fixed(c, 4)},
                 {"mae", Fixed(err / pixels, 4)},
                 {"auroc", "0.5000"},
                 {"pixels", std::to_string(pixels)}});
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status RunGraspnessBench(const BenchOptions& options, std::ostream& out) {
  NGF_ASSIGN_OR_RETURN(std::vector<NamedModel> models, Models(options));
  NGF_RETURN_IF_ERROR(TimeModels(options, models, out));
  if (options.extra.count("data")) {
    // The reference gives the same predictions within 1e-4; quality is measured once.
    std::erase_if(models, [](const NamedModel& m) { return m.name == kOpenCvReference; });
    NGF_RETURN_IF_ERROR(MeasureQuality(options, models, out));
  }
  return absl::OkStatus();
}

}  // namespace ngf::bench
