// Scene::Save and Scene::Load: the file format of scene/scene_state.h.
#include "ngf/scene/scene_state.h"

#include <sys/mman.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>
#include <type_traits>

#include "absl/hash/hash.h"
#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/field/field_io.h"
#include "ngf/io/binary_stream.h"
#include "ngf/io/file.h"
#include "ngf/io/image_io.h"
#include "ngf/scene/scene.h"

namespace ngf::scene {
namespace {

constexpr char kMagic[8] = {'N', 'G', 'F', 'S', 'C', 'E', 'N', 'E'};
constexpr char kEnd[8] = {'N', 'G', 'F', 'S', 'E', 'N', 'D', '!'};
constexpr uint8_t kHasRgb = 1, kHasGraspness = 4;  // bit 2 is reserved

// Visits every SceneConfig value in file order with a (name, value&) callback,
// so writing and reading cannot drift apart.
template <typename C, typename F>
void VisitConfig(C& c, F&& f) {
  auto& m = c.mapper;
  auto& fc = m.field;
  f("field.bounds_W.min.x", fc.bounds_W.min.x());
  f("field.bounds_W.min.y", fc.bounds_W.min.y());
  f("field.bounds_W.min.z", fc.bounds_W.min.z());
  f("field.bounds_W.max.x", fc.bounds_W.max.x());
  f("field.bounds_W.max.y", fc.bounds_W.max.y());
  f("field.bounds_W.max.z", fc.bounds_W.max.z());
  f("field.bound_dividable_m", fc.bound_dividable_m);
  f("field.coarse_res_m", fc.coarse_res_m);
  f("field.fine_res_m", fc.fine_res_m);
  f("field.color_coarse_res_m", fc.color_coarse_res_m);
  f("field.color_fine_res_m", fc.color_fine_res_m);
  f("field.channels", fc.channels);
  f("field.init_std", fc.init_std);
  f("field.beta_init", fc.beta_init);
  f("field.seed", fc.seed);
  f("truncation_m", m.truncation_m);
  f("n_stratified", m.n_stratified);
  f("n_surface", m.n_surface);
  f("rays_per_iteration", m.rays_per_iteration);
  f("first_view_iterations", m.first_view_iterations);
  f("iterations_per_phase", m.iterations_per_phase);
  f("first_view_lr_factor", m.first_view_lr_factor);
  f("plane_lr", m.plane_lr);
  f("decoder_lr", m.decoder_lr);
  f("weights.free_space", m.weights.free_space);
  f("weights.sdf_center", m.weights.sdf_center);
  f("weights.sdf_tail", m.weights.sdf_tail);
  f("weights.depth", m.weights.depth);
  f("weights.color", m.weights.color);
  f("weights.graspness", m.weights.graspness);
  f("max_window_random", m.max_window_random);
  f("head_weight_threshold", m.head_weight_threshold);
  f("spacing_aware_alpha", m.spacing_aware_alpha);
  f("geometry_backward_skip", m.geometry_backward_skip);
  f("train_graspness", m.train_graspness);
  f("release_scratch", m.release_scratch);
  f("phase_b_early_termination", m.phase_b_early_termination);
  f("seed", m.seed);
  f("num_slots", m.num_slots);
  f("mesh.voxel_size_m", c.mesh.voxel_size_m);
  f("mesh.coarse_factor", c.mesh.coarse_factor);
  f("mesh.cull_unobserved", c.mesh.cull_unobserved);
  f("refresh_mesh", c.refresh_mesh);
  f("surface_guided", c.surface_guided);
}

// The keyframe's images as the file stores them (version 4): per present image (depth, then
// colour and graspness as the flags say) a u64 length and a lossless PNG (compression level 1:
// a third of the raw bytes for a tabletop RealSense frame).
absl::StatusOr<std::string> EncodeKeyframeImages(const mapping::Keyframe& kf) {
  std::stringstream out;
  io::BinaryWriter w(out);
  NGF_ASSIGN_OR_RETURN(const std::string depth, io::EncodeU16Png(kf.depth_q));
  w.String(depth);
  if (!kf.rgb.empty()) {
    NGF_ASSIGN_OR_RETURN(const std::string rgb, io::EncodeColorPng(kf.rgb));
    w.String(rgb);
  }
  if (kf.has_graspness()) {
    NGF_ASSIGN_OR_RETURN(const std::string grasp, io::EncodeU16Png(kf.graspness_q));
    w.String(grasp);
  }
  return out.str();
}

// A hash of the images EncodeKeyframeImages encodes, to know a cached encoding is current.
uint64_t ImagesHash(const mapping::Keyframe& kf) {
  auto bytes = [](const auto& image) {
    return absl::string_view(reinterpret_cast<const char*>(image.data()),
                             image.vector().size() * sizeof(*image.data()));
  };
  return absl::Hash<
      std::tuple<int, int, absl::string_view, absl::string_view, absl::string_view>>{}(
      {kf.depth_q.width(), kf.depth_q.height(), bytes(kf.depth_q), bytes(kf.rgb),
       bytes(kf.graspness_q)});
}

uint8_t KeyframeFlags(const mapping::Keyframe& kf) {
  return (kf.rgb.empty() ? 0 : kHasRgb) | (kf.has_graspness() ? kHasGraspness : 0);
}

// Everything of a keyframe before its PNGs.
void WriteKeyframeHeader(const mapping::Keyframe& kf, io::BinaryWriter& w) {
  const CameraIntrinsics& K = kf.intrinsics;
  w.Pod<int32_t>(K.width);
  w.Pod<int32_t>(K.height);
  for (double v : {K.fx, K.fy, K.cx, K.cy}) w.Pod(v);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) w.Pod(kf.T_W_C.R()(r, c));
  }
  for (int r = 0; r < 3; ++r) w.Pod(kf.T_W_C.t()(r));
  w.Pod(KeyframeFlags(kf));
}

// One PNG of a version-4 keyframe: a w×h image of the expected kind.
template <typename T>
absl::Status ReadPng(io::BinaryReader& r, int w, int h, const std::string& what, Image<T>* out) {
  std::string png;
  NGF_RETURN_IF_ERROR(r.String(&png, what + " PNG", uint64_t{1} << 30));
  absl::StatusOr<Image<T>> image;
  if constexpr (std::is_same_v<T, uint16_t>) {
    image = io::DecodeU16Png(png, absl::StrCat(r.context(), " ", what));
  } else {
    image = io::DecodeColorPng(png, absl::StrCat(r.context(), " ", what));
  }
  if (!image.ok()) return DataLoss(image.status().message());
  if (image->width() != w || image->height() != h) {
    return DataLoss(r.context(), ": ", what, " is ", image->width(), "x", image->height(),
                    ", the keyframe ", w, "x", h);
  }
  *out = *std::move(image);
  return absl::OkStatus();
}

// The images of a keyframe, after its flags.
absl::Status ReadKeyframeImages(io::BinaryReader& r, uint8_t flags, int w, int h,
                                const std::string& what, mapping::Keyframe* kf) {
  NGF_RETURN_IF_ERROR(ReadPng(r, w, h, what + " depth", &kf->depth_q));
  if (flags & kHasRgb) NGF_RETURN_IF_ERROR(ReadPng(r, w, h, what + " colour", &kf->rgb));
  if (flags & kHasGraspness) {
    NGF_RETURN_IF_ERROR(ReadPng(r, w, h, what + " graspness", &kf->graspness_q));
  }
  return absl::OkStatus();
}

absl::Status ReadKeyframe(io::BinaryReader& r, int index, mapping::Keyframe* kf) {
  const std::string what = absl::StrCat("keyframe ", index);
  CameraIntrinsics& K = kf->intrinsics;
  int32_t w = 0, h = 0;
  NGF_RETURN_IF_ERROR(r.Pod(&w, what + " width"));
  NGF_RETURN_IF_ERROR(r.Pod(&h, what + " height"));
  K.width = w;
  K.height = h;
  for (double* v : {&K.fx, &K.fy, &K.cx, &K.cy}) {
    NGF_RETURN_IF_ERROR(r.Pod(v, what + " intrinsics"));
  }
  if (!K.Validate().ok() || int64_t{w} * h > (int64_t{1} << 26)) {
    return DataLoss(r.context(), ": ", what, " has invalid intrinsics ", w, "x", h);
  }
  Mat3d R;
  Vec3d t;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) NGF_RETURN_IF_ERROR(r.Pod(&R(i, j), what + " pose"));
  }
  for (int i = 0; i < 3; ++i) NGF_RETURN_IF_ERROR(r.Pod(&t(i), what + " pose"));
  kf->T_W_C = SE3(R, t);
  uint8_t flags = 0;
  NGF_RETURN_IF_ERROR(r.Pod(&flags, what + " flags"));
  if (flags & ~(kHasRgb | kHasGraspness)) {
    return DataLoss(r.context(), ": ", what, " flags ", int{flags}, " invalid");
  }
  return ReadKeyframeImages(r, flags, w, h, what, kf);
}

absl::StatusOr<std::unique_ptr<Scene>> ReadScene(
    std::istream& in, uint64_t size, std::shared_ptr<const graspness::GraspnessModel> model,
    uint64_t max_plane_bytes) {
  io::BinaryReader r(in, "scene state", size);
  char magic[8];
  NGF_RETURN_IF_ERROR(r.Bytes(magic, sizeof(magic), "magic"));
  if (std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) {
    return DataLoss("scene state: bad magic (not an ngf scene file)");
  }
  uint32_t version = 0;
  NGF_RETURN_IF_ERROR(r.Pod(&version, "version"));
  if (version != kSceneStateVersion) {
    return DataLoss("scene state: version ", version, " is not supported (this build reads ",
                    kSceneStateVersion, ")");
  }
  SceneConfig config;
  absl::Status st;
  VisitConfig(config, [&](const char* name, auto& v) {
    if (st.ok()) st = r.Pod(&v, absl::StrCat("config ", name));
  });
  NGF_RETURN_IF_ERROR(st);
  if (absl::Status valid = config.Validate(); !valid.ok()) {
    return DataLoss("scene state: stored config is invalid: ", valid.message());
  }
  std::string model_name;
  NGF_RETURN_IF_ERROR(r.String(&model_name, "model name"));
  if (model != nullptr && !model_name.empty() && model->name() != model_name) {
    return InvalidArgument("scene state was made with graspness model \"", model_name,
                           "\", loading with \"", model->name(), "\"");
  }
  Rng::State rs;
  for (uint64_t& s : rs.s) NGF_RETURN_IF_ERROR(r.Pod(&s, "rng state"));
  NGF_RETURN_IF_ERROR(r.Pod(&rs.cached_normal, "rng state"));
  uint8_t has_cached = 0;
  NGF_RETURN_IF_ERROR(r.Pod(&has_cached, "rng state"));
  rs.has_cached_normal = has_cached != 0;
  uint32_t num_keyframes = 0;
  NGF_RETURN_IF_ERROR(r.Pod(&num_keyframes, "keyframe count"));
  if (num_keyframes > 100000) {
    return DataLoss("scene state: keyframe count ", num_keyframes, " is implausible");
  }
  std::vector<mapping::Keyframe> keyframes(num_keyframes);
  for (uint32_t k = 0; k < num_keyframes; ++k) {
    NGF_RETURN_IF_ERROR(ReadKeyframe(r, static_cast<int>(k), &keyframes[k]));
  }
  const uint64_t plane_bytes = config.mapper.field.NumPlaneValues() * sizeof(float);
  if (plane_bytes > max_plane_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat("scene state: the stored field's planes take ",
                                                     plane_bytes, " bytes, over the limit of ",
                                                     max_plane_bytes));
  }
  NGF_ASSIGN_OR_RETURN(std::unique_ptr<Scene> scene, Scene::Create(config, std::move(model)));
  mapping::Mapper& mapper = scene->mutable_mapper();
  NGF_RETURN_IF_ERROR(field::LoadFieldState(in, &mapper.mutable_field(), &mapper.mutable_adam()));
  char end[8];
  NGF_RETURN_IF_ERROR(r.Bytes(end, sizeof(end), "end marker"));
  if (std::memcmp(end, kEnd, sizeof(kEnd)) != 0) {
    return DataLoss("scene state: bad end marker (corrupt or mismatched data)");
  }
  mapper.rng().set_state(rs);
  mapper.RestoreKeyframes(std::move(keyframes));
  if (config.refresh_mesh && scene->num_views() > 0) {
    NGF_RETURN_IF_ERROR(scene->RefreshMesh().status());
  }
  return scene;
}

// An output stream buffer appending to a std::string reserved up front (an ostringstream
// would regrow and copy a 100 MB state several times).
class StringSink : public std::streambuf {
 public:
  explicit StringSink(std::string* out) : out_(out) {}

 protected:
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    out_->append(s, static_cast<size_t>(n));
    return n;
  }
  int_type overflow(int_type c) override {
    if (c != traits_type::eof()) out_->push_back(static_cast<char>(c));
    return traits_type::not_eof(c);
  }

 private:
  std::string* out_;
};

// Asks for transparent huge pages over the 2 MiB-aligned interior of [p, p + n) (advisory):
// filling a fresh 50 MB buffer otherwise costs ~12 000 page faults, most of Serialize's time.
void AdviseHugePages(char* p, size_t n) {
#ifdef MADV_HUGEPAGE
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(p) + n) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)p;
  (void)n;
#endif
}

// An input stream buffer reading bytes in place (Parse would otherwise copy a 50 MB state
// into an istringstream first).
class ViewSource : public std::streambuf {
 public:
  explicit ViewSource(std::string_view bytes) {
    char* p = const_cast<char*>(bytes.data());  // never written: get area only
    setg(p, p, p + bytes.size());
  }
};

}  // namespace

absl::StatusOr<SceneSnapshot> Scene::Capture() const {
  SceneSnapshot snap;
  snap.cache_ = png_cache_;
  {
    StringSink sink(&snap.head_);
    std::ostream out(&sink);
    io::BinaryWriter w(out);
    w.Bytes(kMagic, sizeof(kMagic));
    w.Pod(kSceneStateVersion);
    VisitConfig(config_, [&w](const char*, const auto& v) { w.Pod(v); });
    w.String(model_ != nullptr ? model_->name() : std::string());
    const Rng::State rs = mapper_->rng().state();
    for (uint64_t s : rs.s) w.Pod(s);
    w.Pod(rs.cached_normal);
    w.Pod<uint8_t>(rs.has_cached_normal ? 1 : 0);
    w.Pod<uint32_t>(static_cast<uint32_t>(mapper_->keyframes().size()));
  }
  const std::vector<mapping::Keyframe>& keyframes = mapper_->keyframes();
  snap.keyframes_.resize(keyframes.size());
  for (size_t k = 0; k < keyframes.size(); ++k) {
    SceneSnapshot::CapturedKeyframe& c = snap.keyframes_[k];
    c.index = k;
    c.hash = ImagesHash(keyframes[k]);
    StringSink sink(&c.header);
    std::ostream out(&sink);
    io::BinaryWriter w(out);
    WriteKeyframeHeader(keyframes[k], w);
  }
  {  // the cache's lock only for the look-up (memory() and Encode take it too)
    std::lock_guard<std::mutex> lock(png_cache_->mu);
    png_cache_->entries.resize(keyframes.size());
    for (SceneSnapshot::CapturedKeyframe& c : snap.keyframes_) {
      const auto& [hash, png] = png_cache_->entries[c.index];
      if (png != nullptr && hash == c.hash) c.png = png;
    }
  }
  for (SceneSnapshot::CapturedKeyframe& c : snap.keyframes_) {
    if (c.png == nullptr) c.raw = std::make_shared<const mapping::Keyframe>(keyframes[c.index]);
  }
  size_t plane_bytes = 0;
  for (int b = 0; b < field::kNumBranches; ++b) {
    plane_bytes += mapper_->field().planes(b).num_values() * sizeof(float);
  }
  snap.tail_.reserve(3 * plane_bytes + (1 << 20));  // at most the planes and their two moments
  AdviseHugePages(snap.tail_.data(), snap.tail_.capacity());
  StringSink sink(&snap.tail_);
  std::ostream out(&sink);
  NGF_RETURN_IF_ERROR(field::SaveFieldState(mapper_->field(), &mapper_->adam(), out));
  out.write(kEnd, sizeof(kEnd));
  if (!out) return DataLoss("capturing the scene state failed");
  return snap;
}

int SceneSnapshot::keyframes_to_encode() const {
  int n = 0;
  for (const CapturedKeyframe& c : keyframes_) n += c.png == nullptr;
  return n;
}

absl::StatusOr<std::string> SceneSnapshot::Encode() const {
  std::vector<std::shared_ptr<const std::string>> pngs(keyframes_.size());
  size_t total = head_.size() + tail_.size();
  for (size_t k = 0; k < keyframes_.size(); ++k) {
    const CapturedKeyframe& c = keyframes_[k];
    pngs[k] = c.png;
    if (pngs[k] == nullptr) {
      NGF_ASSIGN_OR_RETURN(std::string bytes, EncodeKeyframeImages(*c.raw));
      pngs[k] = std::make_shared<const std::string>(std::move(bytes));
      // For the next snapshot; the hash tells it whether the keyframe is still this one.
      std::lock_guard<std::mutex> lock(cache_->mu);
      if (c.index < cache_->entries.size()) cache_->entries[c.index] = {c.hash, pngs[k]};
    }
    total += c.header.size() + pngs[k]->size();
  }
  std::string bytes;
  bytes.reserve(total);
  AdviseHugePages(bytes.data(), bytes.capacity());
  bytes += head_;
  for (size_t k = 0; k < keyframes_.size(); ++k) {
    bytes += keyframes_[k].header;
    bytes += *pngs[k];
  }
  bytes += tail_;
  return bytes;
}

absl::Status Scene::Save(const std::string& path) const {
  NGF_ASSIGN_OR_RETURN(const std::string bytes, Serialize());
  // Into a temporary file next to `path`, renamed over it when complete: a crash or a full
  // disk never leaves a torn file or a stale temporary (the OS reason is reported).
  return io::WriteFileAtomic(path, bytes);
}

absl::StatusOr<std::string> Scene::Serialize() const {
  NGF_ASSIGN_OR_RETURN(const SceneSnapshot snap, Capture());
  return snap.Encode();
}

absl::StatusOr<std::unique_ptr<Scene>> Scene::Load(
    const std::string& path, std::shared_ptr<const graspness::GraspnessModel> model,
    uint64_t max_plane_bytes) {
  NGF_RETURN_IF_ERROR(io::CheckRegularFile(path, "scene state"));
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound("cannot open scene state ", path);
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return NotFound("cannot read the size of scene state ", path, ": ", ec.message());
  auto scene = ReadScene(in, size, std::move(model), max_plane_bytes);
  if (!scene.ok()) return Annotate(scene.status(), absl::StrCat("loading ", path));
  return scene;
}

absl::StatusOr<std::unique_ptr<Scene>> Scene::Parse(
    std::string_view bytes, const std::string& name,
    std::shared_ptr<const graspness::GraspnessModel> model, uint64_t max_plane_bytes) {
  ViewSource source(bytes);
  std::istream in(&source);
  auto scene = ReadScene(in, bytes.size(), std::move(model), max_plane_bytes);
  if (!scene.ok()) return Annotate(scene.status(), absl::StrCat("loading ", name));
  return scene;
}

}  // namespace ngf::scene
