#include "ngf/field/field_io.h"

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"
#include "ngf/field/seeded_planes.h"
#include "ngf/io/binary_stream.h"

namespace ngf::field {
namespace {

constexpr char kMagic[8] = {'N', 'G', 'F', 'F', 'I', 'E', 'L', 'D'};
constexpr char kEnd[8] = {'N', 'G', 'F', 'F', 'E', 'N', 'D', '!'};

using Writer = io::BinaryWriter;

// The config values that define shapes, in file order.
struct ConfigValue {
  const char* name;
  float value;
};
std::vector<ConfigValue> ShapeValues(const FieldConfig& c) {
  return {{"bounds_W.min.x", c.bounds_W.min.x()},
          {"bounds_W.min.y", c.bounds_W.min.y()},
          {"bounds_W.min.z", c.bounds_W.min.z()},
          {"bounds_W.max.x", c.bounds_W.max.x()},
          {"bounds_W.max.y", c.bounds_W.max.y()},
          {"bounds_W.max.z", c.bounds_W.max.z()},
          {"bound_dividable_m", c.bound_dividable_m},
          {"coarse_res_m", c.coarse_res_m},
          {"fine_res_m", c.fine_res_m},
          {"color_coarse_res_m", c.color_coarse_res_m},
          {"color_fine_res_m", c.color_fine_res_m}};
}

const char* kLevelName[kLevels] = {"coarse", "fine"};
const char* kAxesName[kPlanesPerLevel] = {"xy", "xz", "yz"};

std::string PlaneName(int b, int p) {
  return absl::StrCat(BranchName(b), " ", kLevelName[p / kPlanesPerLevel], " ",
                      kAxesName[p % kPlanesPerLevel], " plane");
}

// A range of texels [first, first + count) stored explicitly.
struct Run {
  uint32_t first;
  uint32_t count;
};
using Runs = std::vector<Run>;

bool AllZero(const float* v) {
  uint32_t any = 0;
  for (int k = 0; k < kChannels; ++k) {
    uint32_t u;
    std::memcpy(&u, &v[k], sizeof(u));
    any |= u;
  }
  return any == 0;  // bit for bit: -0.0 is stored
}

// The texels of branch b that differ from the seeded planes or have non-zero moments, as runs.
Runs ChangedRuns(const FeaturePlanes& planes, const FeaturePlanes& seeded, const AdamState* adam,
                 int b) {
  Runs runs;
  const float* p = planes.data().data();
  const float* p0 = seeded.data().data();
  const float* m = adam != nullptr ? adam->plane_m(b).data() : nullptr;
  const float* v = adam != nullptr ? adam->plane_v(b).data() : nullptr;
  for (uint32_t t = 0; t < planes.num_texels(); ++t) {
    const size_t o = size_t{t} * kChannels;
    const bool changed = std::memcmp(p + o, p0 + o, kChannels * sizeof(float)) != 0 ||
                         (m != nullptr && (!AllZero(m + o) || !AllZero(v + o)));
    if (!changed) continue;
    if (!runs.empty() && runs.back().first + runs.back().count == t) {
      ++runs.back().count;
    } else {
      runs.push_back({t, 1});
    }
  }
  return runs;
}

// The values of the runs' texels, run after run.
void WriteRunValues(const Runs& runs, absl::Span<const float> values, Writer& w) {
  for (const Run& r : runs) {
    w.Floats(values.subspan(size_t{r.first} * kChannels, size_t{r.count} * kChannels));
  }
}

size_t RunValues(const Runs& runs) {
  size_t n = 0;
  for (const Run& r : runs) n += r.count;
  return n * kChannels;
}

// Reads a run table and checks it: ascending, non-overlapping, inside [0, num_texels).
absl::Status ReadRuns(io::BinaryReader& r, uint32_t num_texels, const std::string& name,
                      Runs* runs) {
  uint32_t n = 0;
  NGF_RETURN_IF_ERROR(r.Pod(&n, name + " run count"));
  if (n > num_texels) {
    return DataLoss("field state: ", name, " has ", n, " runs, more than its ", num_texels,
                    " texels");
  }
  NGF_RETURN_IF_ERROR(r.Array(runs, n, name + " runs"));
  uint64_t end = 0;
  for (const Run& run : *runs) {
    if (run.count == 0 || run.first < end || uint64_t{run.first} + run.count > num_texels) {
      return DataLoss("field state: ", name, " run [", run.first, ", +", run.count,
                      ") is empty, out of order or outside its ", num_texels, " texels");
    }
    end = uint64_t{run.first} + run.count;
  }
  return absl::OkStatus();
}

// Writes `values` (the runs' texels, run after run) into `out` at the runs.
void ScatterRuns(const Runs& runs, const std::vector<float>& values, absl::Span<float> out) {
  size_t at = 0;
  for (const Run& r : runs) {
    const size_t n = size_t{r.count} * kChannels;
    std::memcpy(out.data() + size_t{r.first} * kChannels, values.data() + at, n * sizeof(float));
    at += n;
  }
}

}  // namespace

absl::Status SaveFieldState(const NeuralGraspnessField& field, const SparseAdam* adam,
                            std::ostream& out) {
  Writer w(out);
  w.Bytes(kMagic, sizeof(kMagic));
  w.Pod(kFieldStateVersion);
  const FieldConfig& c = field.config();
  for (const ConfigValue& v : ShapeValues(c)) w.Pod(v.value);
  w.Pod(static_cast<int32_t>(c.channels));
  w.Pod(c.init_std);
  w.Pod(c.beta_init);
  w.Pod(c.seed);
  const AdamState* moments = adam != nullptr ? &adam->state() : nullptr;
  std::array<Runs, kNumBranches> runs;
  for (int b = 0; b < kNumBranches; ++b) {
    const FeaturePlanes& planes = field.planes(b);
    for (int p = 0; p < kPlanesPerSet; ++p) {
      w.Pod(static_cast<int32_t>(planes.shape(p).width));
      w.Pod(static_cast<int32_t>(planes.shape(p).height));
    }
    runs[b] = ChangedRuns(planes, *SeededPlanes(c, b), moments, b);
    w.Pod(static_cast<uint32_t>(runs[b].size()));
    w.Array<Run>(runs[b]);
    WriteRunValues(runs[b], planes.data(), w);
  }
  for (int b = 0; b < kNumBranches; ++b) {
    w.Pod(static_cast<int32_t>(field.decoder(b).out_dim()));
    w.Floats(field.decoder(b).params());
  }
  w.Pod(field.beta());
  w.Pod(static_cast<uint8_t>(adam != nullptr));
  if (adam != nullptr) {
    const AdamOptions& o = adam->options();
    for (float lr : o.lr) w.Pod(lr);
    w.Pod(o.beta1);
    w.Pod(o.beta2);
    w.Pod(o.eps);
    const AdamState& s = adam->state();
    for (int g = 0; g < kNumParamGroups; ++g) w.Pod(s.step(g));
    for (int b = 0; b < kNumBranches; ++b) {
      WriteRunValues(runs[b], s.plane_m(b), w);
      WriteRunValues(runs[b], s.plane_v(b), w);
      w.Floats(s.decoder_m(b));
      w.Floats(s.decoder_v(b));
    }
    w.Pod(s.beta_m());
    w.Pod(s.beta_v());
  }
  w.Bytes(kEnd, sizeof(kEnd));
  out.flush();
  if (!w.ok()) return DataLoss("field state: writing to the output stream failed");
  return absl::OkStatus();
}

absl::Status LoadFieldState(std::istream& in, NeuralGraspnessField* field, SparseAdam* adam) {
  io::BinaryReader r(in, "field state");
  char magic[8];
  NGF_RETURN_IF_ERROR(r.Bytes(magic, sizeof(magic), "the magic"));
  if (std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) {
    return DataLoss("field state: bad magic (not an ngf field state)");
  }
  uint32_t version = 0;
  NGF_RETURN_IF_ERROR(r.Pod(&version, "the version"));
  if (version != kFieldStateVersion && version != 1) {
    return DataLoss("field state: version ", version, " is not supported (this build reads 1 and ",
                    kFieldStateVersion, ")");
  }
  const FieldConfig& c = field->config();
  for (const ConfigValue& v : ShapeValues(c)) {
    float stored;
    NGF_RETURN_IF_ERROR(r.Pod(&stored, absl::StrCat("config ", v.name)));
    if (std::memcmp(&stored, &v.value, sizeof(float)) != 0) {
      return InvalidArgument("field state: ", v.name, " stored ", stored, ", field has ", v.value);
    }
  }
  int32_t channels;
  NGF_RETURN_IF_ERROR(r.Pod(&channels, "config channels"));
  if (channels != c.channels) {
    return InvalidArgument("field state: channels stored ", channels, ", field has ", c.channels);
  }
  float init_std, beta_init;
  uint64_t seed;
  NGF_RETURN_IF_ERROR(r.Pod(&init_std, "config init_std"));
  NGF_RETURN_IF_ERROR(r.Pod(&beta_init, "config beta_init"));
  NGF_RETURN_IF_ERROR(r.Pod(&seed, "config seed"));
  if (!(std::isfinite(init_std) && init_std >= 0)) {  // it seeds the texels not stored
    return DataLoss("field state: init_std ", init_std, " is not finite and >= 0");
  }

  // Version 1 stores every texel (one run over all of them); version 2 the runs of texels that
  // differ from the planes seeded by the stored init_std and seed.
  std::array<Runs, kNumBranches> runs;
  std::array<std::vector<float>, kNumBranches> planes, decoders;
  for (int b = 0; b < kNumBranches; ++b) {
    const FeaturePlanes& fp = field->planes(b);
    for (int p = 0; p < kPlanesPerSet; ++p) {
      int32_t wh[2];
      NGF_RETURN_IF_ERROR(r.Bytes(wh, sizeof(wh), PlaneName(b, p) + " shape"));
      if (wh[0] != fp.shape(p).width || wh[1] != fp.shape(p).height) {
        return InvalidArgument("field state: ", PlaneName(b, p), " stored ", wh[0], "x", wh[1],
                               ", field has ", fp.shape(p).width, "x", fp.shape(p).height);
      }
    }
    const std::string name = absl::StrCat(BranchName(b), " planes");
    if (version == 1) {
      runs[b] = {Run{0, fp.num_texels()}};
    } else {
      NGF_RETURN_IF_ERROR(ReadRuns(r, fp.num_texels(), name, &runs[b]));
    }
    NGF_RETURN_IF_ERROR(r.Floats(&planes[b], RunValues(runs[b]), name));
  }
  for (int b = 0; b < kNumBranches; ++b) {
    int32_t out_dim;
    const std::string name = absl::StrCat(BranchName(b), " decoder");
    NGF_RETURN_IF_ERROR(r.Pod(&out_dim, name + " output size"));
    if (out_dim != field->decoder(b).out_dim()) {
      return InvalidArgument("field state: ", name, " output size stored ", out_dim, ", field has ",
                             field->decoder(b).out_dim());
    }
    NGF_RETURN_IF_ERROR(r.Floats(&decoders[b], field->decoder(b).num_params(), name));
  }
  float beta;
  NGF_RETURN_IF_ERROR(r.Pod(&beta, "beta"));
  uint8_t has_adam;
  NGF_RETURN_IF_ERROR(r.Pod(&has_adam, "the optimiser flag"));
  if (has_adam > 1) return DataLoss("field state: optimiser flag ", int{has_adam}, " invalid");

  AdamOptions options;
  std::array<int64_t, kNumParamGroups> steps{};
  std::array<std::vector<float>, kNumBranches> pm, pv, dm, dv;
  float beta_m = 0, beta_v = 0;
  if (has_adam) {
    for (float& lr : options.lr) NGF_RETURN_IF_ERROR(r.Pod(&lr, "optimiser learning rates"));
    NGF_RETURN_IF_ERROR(r.Pod(&options.beta1, "optimiser beta1"));
    NGF_RETURN_IF_ERROR(r.Pod(&options.beta2, "optimiser beta2"));
    NGF_RETURN_IF_ERROR(r.Pod(&options.eps, "optimiser eps"));
    NGF_RETURN_IF_ERROR(options.Validate());
    for (int64_t& s : steps) NGF_RETURN_IF_ERROR(r.Pod(&s, "optimiser steps"));
    for (int b = 0; b < kNumBranches; ++b) {
      const size_t np = RunValues(runs[b]);
      const size_t nd = field->decoder(b).num_params();
      const std::string name = absl::StrCat(BranchName(b), " optimiser moments");
      NGF_RETURN_IF_ERROR(r.Floats(&pm[b], np, name));
      NGF_RETURN_IF_ERROR(r.Floats(&pv[b], np, name));
      NGF_RETURN_IF_ERROR(r.Floats(&dm[b], nd, name));
      NGF_RETURN_IF_ERROR(r.Floats(&dv[b], nd, name));
    }
    NGF_RETURN_IF_ERROR(r.Pod(&beta_m, "optimiser beta moments"));
    NGF_RETURN_IF_ERROR(r.Pod(&beta_v, "optimiser beta moments"));
  }
  char end[8];
  NGF_RETURN_IF_ERROR(r.Bytes(end, sizeof(end), "the end marker"));
  if (std::memcmp(end, kEnd, sizeof(kEnd)) != 0) {
    return DataLoss("field state: bad end marker (corrupt or mismatched data)");
  }

  // Commit.
  auto copy = [](const std::vector<float>& src, absl::Span<float> dst) {
    std::memcpy(dst.data(), src.data(), src.size() * sizeof(float));
  };
  for (int b = 0; b < kNumBranches; ++b) {
    if (version != 1) {
      const std::shared_ptr<const FeaturePlanes> seeded = SeededPlanes(c, b, init_std, seed);
      std::memcpy(field->planes(b).data().data(), seeded->data().data(),
                  seeded->num_values() * sizeof(float));
    }
    ScatterRuns(runs[b], planes[b], field->planes(b).data());
    copy(decoders[b], field->decoder(b).params());
  }
  field->beta() = beta;
  if (adam != nullptr) {
    if (!has_adam) {
      adam->Reset();
    } else {
      NGF_RETURN_IF_ERROR(adam->set_options(options));
      adam->Reset();  // fresh zero pages: the texels outside the runs cost no memory
      AdamState& s = adam->state();
      for (int g = 0; g < kNumParamGroups; ++g) s.step(g) = steps[g];
      for (int b = 0; b < kNumBranches; ++b) {
        ScatterRuns(runs[b], pm[b], s.plane_m(b));
        ScatterRuns(runs[b], pv[b], s.plane_v(b));
        copy(dm[b], s.decoder_m(b));
        copy(dv[b], s.decoder_v(b));
      }
      s.beta_m() = beta_m;
      s.beta_v() = beta_v;
    }
  }
  return absl::OkStatus();
}

}  // namespace ngf::field
