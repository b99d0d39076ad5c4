#include "ngf/graspness/onnx_model.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <mutex>
#include <new>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "graspness/onnx_read.h"
#include "graspness/unet_runtime.h"
#include "ngf/core/status.h"
#include "ngf/core/warning.h"
#include "ngf/graspness/model_input.h"
#include "ngf/io/file.h"

#ifndef NGF_DEFAULT_MODEL_DIR
#define NGF_DEFAULT_MODEL_DIR "models"
#endif

namespace ngf::graspness {
namespace {

constexpr int kOutputChannels = 2;
constexpr int kProbeSize = 16;
constexpr uint64_t kMaxModelBytes = 256ull << 20;

constexpr int kRuntimeProbeWidth = 48, kRuntimeProbeHeight = 32;
constexpr float kRuntimeTolerance = 1e-4f;

int RoundUp4(int x) { return (x + 3) / 4 * 4; }

// Input planes like a view's: a sloping table at 0.4–0.6 m with a raised block whose normals
// tilt, and a hole with no depth; for comparing ngf's runtime with OpenCV DNN at load time.
std::vector<float> RuntimeProbe(int w, int h) {
  const size_t n = static_cast<size_t>(w) * h;
  std::vector<float> p(kGraspnessInputChannels * n, 0.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (x >= w / 2 && x < w / 2 + 5 && y >= 3 && y < 9) continue;  // no depth
      const bool block = x > w / 4 && x < w / 2 && y > h / 4 && y < 3 * h / 4;
      const float height = block ? 0.06f + 0.002f * x : 0.0f;
      p[i] = 0.4f + 0.2f * y / h - height;
      p[n + i] = height;
      const float nx = block ? 0.3f * std::sin(0.3f * x) : 0.0f, ny = block ? 0.2f : -0.1f;
      const float nz = -std::sqrt(1.0f - nx * nx - ny * ny);
      p[2 * n + i] = nx;
      p[3 * n + i] = ny;
      p[4 * n + i] = nz;
    }
  }
  return p;
}

float MaxAbsDiff(const std::vector<float>& a, const std::vector<float>& b) {
  float d = a.size() == b.size() ? 0.0f : INFINITY;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    const float e = std::fabs(a[i] - b[i]);
    d = e > d || e != e ? e : d;
  }
  return d;
}

// Runs `net` on a 1 × C × H × W blob of `planes`; the output planes, or the OpenCV error.
absl::StatusOr<GraspnessNetworkOutput> Forward(cv::dnn::Net& net, const std::string& path,
                                               const std::vector<float>& planes, int width,
                                               int height) {
  const int shape[4] = {1, kGraspnessInputChannels, height, width};
  // The blob views the caller's planes; setInput copies them.
  const cv::Mat blob(4, shape, CV_32F, const_cast<float*>(planes.data()));
  cv::Mat out;
  try {
    net.setInput(blob);
    out = net.forward();
  } catch (const cv::Exception& e) {
    return InvalidArgument("graspness model ", path, ": OpenCV DNN failed on a 1x",
                           kGraspnessInputChannels, "x", height, "x", width, " input: ", e.msg);
  } catch (const std::exception& e) {
    return absl::ResourceExhaustedError(
        absl::StrCat("graspness model ", path, ": OpenCV DNN failed: ", e.what()));
  }
  if (out.dims != 4 || out.size[0] != 1 || out.size[1] != kOutputChannels ||
      out.size[2] != height || out.size[3] != width || out.type() != CV_32F) {
    std::string got;
    for (int d = 0; d < out.dims; ++d) {
      if (d > 0) got += 'x';
      got += std::to_string(out.size[d]);
    }
    return InvalidArgument("graspness model ", path, ": output shape ", got, " for a 1x",
                           kGraspnessInputChannels, "x", height, "x", width,
                           " input; the contract is 1x", kOutputChannels, "x", height, "x", width,
                           " float32");
  }
  GraspnessNetworkOutput o;
  o.width = width;
  o.height = height;
  const size_t n = static_cast<size_t>(width) * height;
  const float* p = out.ptr<float>();
  o.graspness.assign(p, p + n);
  o.objectness.assign(p + n, p + 2 * n);
  return o;
}

}  // namespace

// Networks built from one file's bytes; each is used by one caller at a time.
class OnnxGraspnessModel::Pool {
 public:
  Pool(std::string bytes, int limit) : bytes_(std::move(bytes)), limit_(limit) {}

  struct Entry {
    cv::dnn::Net net;
    int width = 0, height = 0;  // the input shape it last ran
  };

  // A free network, preferring one planned for width × height; builds one while under the
  // limit, else waits.
  absl::StatusOr<Entry*> Acquire(const std::string& path, int width, int height) {
    std::unique_lock<std::mutex> lock(mu_);
    for (;;) {
      if (!free_.empty()) {
        auto it = std::find_if(free_.begin(), free_.end(), [&](const Entry* e) {
          return e->width == width && e->height == height;
        });
        if (it == free_.end()) it = free_.begin();
        Entry* e = *it;
        free_.erase(it);
        return e;
      }
      if (static_cast<int>(all_.size()) < limit_) break;
      cv_.wait(lock);
    }
    auto entry = std::make_unique<Entry>();
    absl::StatusOr<cv::dnn::Net> net = internal::ReadOnnxNet(bytes_);
    if (!net.ok()) return Annotate(net.status(), absl::StrCat("graspness model ", path));
    entry->net = *std::move(net);
    if (entry->net.empty()) {
      return InvalidArgument("graspness model ", path, ": OpenCV DNN read an empty network");
    }
    entry->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    entry->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    all_.push_back(std::move(entry));
    return all_.back().get();
  }

  void Release(Entry* e) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      free_.push_back(e);
    }
    cv_.notify_one();
  }

  int built() const {
    std::lock_guard<std::mutex> lock(mu_);
    return static_cast<int>(all_.size());
  }

 private:
  const std::string bytes_;
  const int limit_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::unique_ptr<Entry>> all_;
  std::vector<Entry*> free_;
};

absl::Status OnnxGraspnessConfig::Validate() const {
  if (!std::isfinite(objectness_threshold) || objectness_threshold < 0 ||
      objectness_threshold > 1) {
    return InvalidArgument("OnnxGraspnessConfig.objectness_threshold=", objectness_threshold,
                           ": must be in [0, 1]");
  }
  if (working_width < 0 || working_width > CameraIntrinsics::kMaxImageSide) {
    return InvalidArgument("OnnxGraspnessConfig.working_width=", working_width, ": must be in [0, ",
                           CameraIntrinsics::kMaxImageSide, "] (0: native)");
  }
  if (runtime != GraspnessRuntime::kAuto && runtime != GraspnessRuntime::kOpenCv) {
    return InvalidArgument("OnnxGraspnessConfig.runtime=", static_cast<int>(runtime),
                           ": not a GraspnessRuntime");
  }
  if (max_networks < 0 || max_networks > 1024) {
    return InvalidArgument("OnnxGraspnessConfig.max_networks=", max_networks,
                           ": must be in [0, 1024] (0: one per hardware thread)");
  }
  return absl::OkStatus();
}

OnnxGraspnessModel::OnnxGraspnessModel(std::string path, const OnnxGraspnessConfig& config,
                                       std::unique_ptr<Pool> pool)
    : path_(std::move(path)), config_(config), pool_(std::move(pool)) {}

OnnxGraspnessModel::~OnnxGraspnessModel() = default;

absl::StatusOr<std::unique_ptr<OnnxGraspnessModel>> OnnxGraspnessModel::Load(
    const std::string& path, const OnnxGraspnessConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  absl::StatusOr<std::string> bytes = io::ReadFile(path, kMaxModelBytes);
  if (!bytes.ok()) {
    return absl::Status(bytes.status().code(),
                        "graspness model: " + std::string(bytes.status().message()));
  }
  if (bytes->empty()) return InvalidArgument("graspness model ", path, ": the file is empty");
  std::unique_ptr<internal::UnetRuntime> native;
  if (config.runtime == GraspnessRuntime::kAuto) {
    absl::StatusOr<std::unique_ptr<internal::UnetRuntime>> rt =
        internal::UnetRuntime::FromOnnx(*bytes);
    if (rt.ok()) {
      native = *std::move(rt);
    } else if (!absl::IsNotFound(rt.status())) {
      // OpenCV could not read it (or ran out of memory doing so): the pool would only try again.
      return Annotate(rt.status(), absl::StrCat("graspness model ", path));
    }  // NotFound: not the shipped architecture, OpenCV DNN runs it
  }
  const int limit = config.max_networks > 0
                        ? config.max_networks
                        : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::unique_ptr<OnnxGraspnessModel> model(
      new OnnxGraspnessModel(path, config, std::make_unique<Pool>(*std::move(bytes), limit)));
  // The contract check: one run on a zero input.
  const std::vector<float> probe(
      static_cast<size_t>(kGraspnessInputChannels) * kProbeSize * kProbeSize, 0.0f);
  absl::StatusOr<GraspnessNetworkOutput> out = model->Run(probe, kProbeSize, kProbeSize);
  if (!out.ok()) return out.status();
  if (native != nullptr) {
    // ngf's runtime must give what OpenCV DNN gives (the tail after the head, which the
    // architecture check does not read, included).
    const std::vector<float> planes = RuntimeProbe(kRuntimeProbeWidth, kRuntimeProbeHeight);
    NGF_ASSIGN_OR_RETURN(const GraspnessNetworkOutput cv_out,
                         model->Run(planes, kRuntimeProbeWidth, kRuntimeProbeHeight));
    const GraspnessNetworkOutput ngf_out =
        native->Run(planes, kRuntimeProbeWidth, kRuntimeProbeHeight);
    const float dg = MaxAbsDiff(cv_out.graspness, ngf_out.graspness);
    const float dobj = MaxAbsDiff(cv_out.objectness, ngf_out.objectness);
    const float d = dg > dobj || dg != dg ? dg : dobj;  // NaN wins
    if (d <= kRuntimeTolerance) {
      model->native_ = std::move(native);
    } else {
      Warn(absl::StrCat("graspness model ", path, ": ngf's runtime differs from OpenCV DNN by ", d,
                        " on the probe input; running it on OpenCV DNN"));
    }
  }
  return model;
}

absl::StatusOr<GraspnessNetworkOutput> OnnxGraspnessModel::Run(const std::vector<float>& planes,
                                                               int width, int height) const {
  if (width <= 0 || height <= 0 || width % 4 != 0 || height % 4 != 0) {
    return InvalidArgument("graspness model ", path_, ": input size ", width, "x", height,
                           " must be positive multiples of 4");
  }
  if (planes.size() != static_cast<size_t>(kGraspnessInputChannels) * width * height) {
    return InvalidArgument("graspness model ", path_, ": ", planes.size(), " input values for ",
                           kGraspnessInputChannels, "x", height, "x", width);
  }
  if (native_ != nullptr) {
    try {
      return native_->Run(planes, width, height);
    } catch (const std::bad_alloc&) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "graspness model ", path_, ": no memory for a ", width, "x", height, " input"));
    }
  }
  NGF_ASSIGN_OR_RETURN(Pool::Entry * entry, pool_->Acquire(path_, width, height));
  // Back to the pool on every path out, exceptions included.
  struct Returner {
    Pool* pool;
    Pool::Entry* entry;
    ~Returner() { pool->Release(entry); }
  } returner{pool_.get(), entry};
  absl::StatusOr<GraspnessNetworkOutput> out = Forward(entry->net, path_, planes, width, height);
  entry->width = width;
  entry->height = height;
  return out;
}

absl::StatusOr<FloatImage> OnnxGraspnessModel::PredictNative(const RgbdFrame& frame) const {
  NGF_ASSIGN_OR_RETURN(const std::vector<float> planes, PrepareGraspnessInput(frame));
  const int w = frame.depth_m.width(), h = frame.depth_m.height();
  const int pw = RoundUp4(w), ph = RoundUp4(h);
  std::vector<float> padded;
  const std::vector<float>* input = &planes;
  if (pw != w || ph != h) {
    padded.assign(static_cast<size_t>(kGraspnessInputChannels) * pw * ph, 0.0f);
    for (int c = 0; c < kGraspnessInputChannels; ++c) {
      for (int v = 0; v < h; ++v) {
        std::copy_n(planes.data() + (static_cast<size_t>(c) * h + v) * w, w,
                    padded.data() + (static_cast<size_t>(c) * ph + v) * pw);
      }
    }
    input = &padded;
  }
  NGF_ASSIGN_OR_RETURN(const GraspnessNetworkOutput out, Run(*input, pw, ph));
  FloatImage g(w, h, 1, 0.0f);
  const float threshold = static_cast<float>(config_.objectness_threshold);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * pw + u;
      if (frame.depth_m.at(u, v) > 0 && out.objectness[i] >= threshold) {
        const float x = out.graspness[i];
        g.at(u, v) = x > 0.0f ? std::min(x, 1.0f) : 0.0f;  // NaN → 0
      }
    }
  }
  return g;
}

absl::StatusOr<FloatImage> OnnxGraspnessModel::Predict(const RgbdFrame& frame) const {
  NGF_RETURN_IF_ERROR(frame.Validate());
  const int w = frame.depth_m.width();
  if (config_.working_width == 0 || w <= 1.5 * config_.working_width) {
    return PredictNative(frame);
  }
  const int f = static_cast<int>(std::lround(static_cast<double>(w) / config_.working_width));
  NGF_ASSIGN_OR_RETURN(const RgbdFrame small, DecimateFrame(frame, f));
  NGF_ASSIGN_OR_RETURN(const FloatImage gs, PredictNative(small));
  return ExpandToFrame(gs, f, frame);
}

int OnnxGraspnessModel::networks_built() const { return pool_->built(); }

std::string OnnxGraspnessModel::runtime() const { return native_ != nullptr ? "ngf" : "opencv"; }

std::string DefaultGraspnessModelPath() {
  if (const char* env = std::getenv("NGF_MODEL_DIR"); env != nullptr && *env != '\0') {
    return std::string(env) + "/graspness_fcn.onnx";
  }
  return std::string(NGF_DEFAULT_MODEL_DIR) + "/graspness_fcn.onnx";
}

}  // namespace ngf::graspness
