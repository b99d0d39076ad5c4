#include "graspness/unet_runtime.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/dnn/all_layers.hpp>
#include <utility>

#include "absl/strings/str_cat.h"
#include "graspness/kernels/conv_kernels.h"
#include "graspness/onnx_read.h"
#include "ngf/core/status.h"
#include "ngf/graspness/model_input.h"

namespace ngf::graspness::internal {
namespace {

int RoundUp(int x, int m) { return (x + m - 1) / m * m; }

// Floats between the starts of two rows of an activation plane `w` pixels wide: room for the
// left border, the kernels' whole chunks and the right border's reads.
int RowStride(int w) { return RoundUp(w, kMaxConvChunk) + kMaxConvChunk; }

// `c` planes of h × w activations, each with a one-pixel border of zeros (h + 2 rows of
// `stride` floats; pixel (x, y) at row y + 1, column x + 1). Columns past w + 1 are zero too.
struct Tensor {
  int c = 0, h = 0, w = 0, stride = 0;
  std::vector<float> data;

  // Keeps the values when the shape is unchanged (the borders are zero from the last run), else
  // reallocates all zeros.
  void Reshape(int channels, int height, int width) {
    if (channels == c && height == h && width == w) return;
    c = channels;
    h = height;
    w = width;
    stride = RowStride(width);
    data.assign(static_cast<size_t>(c) * (h + 2) * stride, 0.0f);
  }
  float* plane(int ch) { return data.data() + static_cast<size_t>(ch) * (h + 2) * stride; }
  const float* plane(int ch) const {
    return data.data() + static_cast<size_t>(ch) * (h + 2) * stride;
  }
  // Pixel (0, y).
  float* row(int ch, int y) { return plane(ch) + static_cast<size_t>(y + 1) * stride + 1; }
  const float* row(int ch, int y) const {
    return plane(ch) + static_cast<size_t>(y + 1) * stride + 1;
  }
};

}  // namespace

struct UnetRuntime::Layer {
  int cin = 0, cout = 0, co_stride = 0;
  bool relu = false;
  // Convolutions: tap k = (ci · kh + ky) · kw + kx major, then the output channel. Transposed
  // convolutions: four blocks (dy · 2 + dx), each cin × co_stride.
  std::vector<float> weights;
  std::vector<float> bias;  // co_stride values, 0 past cout
};

struct UnetRuntime::Workspace {
  int width = 0, height = 0;
  Tensor x, e0a, e0, e0_even, e0_odd, e1a, e1, e1_even, e1_odd, e2a, e2b, e2, u1, d1, u0, d0;
};

class UnetRuntime::WorkspacePool {
 public:
  std::unique_ptr<Workspace> Acquire(int width, int height) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = std::find_if(free_.begin(), free_.end(), [&](const std::unique_ptr<Workspace>& w) {
      return w->width == width && w->height == height;
    });
    if (it == free_.end() && !free_.empty()) it = free_.begin();
    if (it == free_.end()) return std::make_unique<Workspace>();
    std::unique_ptr<Workspace> w = std::move(*it);
    free_.erase(it);
    return w;
  }
  void Release(std::unique_ptr<Workspace> w) {
    std::lock_guard<std::mutex> lock(mu_);
    free_.push_back(std::move(w));
  }

 private:
  std::mutex mu_;
  std::vector<std::unique_ptr<Workspace>> free_;
};

namespace {

using Layer = UnetRuntime::Layer;

// Zeroes row y's columns past the plane's width (the kernels write whole chunks).
void ZeroRowTail(Tensor* t, int ch, int y) {
  float* r = t->row(ch, y);
  std::fill(r + t->w, t->plane(ch) + static_cast<size_t>(y + 2) * t->stride, 0.0f);
}

// Output rows [0, h) of `L` into `out` (h × w): `taps(y, ptrs)` points ptrs[k] at the input under
// output pixel (0, y) for each tap k; the kernel sums, the row tails are zeroed.
template <typename Taps>
void ConvRows(const Layer& L, int h, int w, Tensor* out, const Taps& taps) {
  out->Reshape(L.cout, h, w);
  const ConvKernels& kern = ActiveConvKernels();
  const int k_count = static_cast<int>(L.weights.size() / L.co_stride);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& r) {
    std::vector<const float*> ptrs(k_count);
    std::vector<float*> outs(L.cout);
    for (int y = r.begin(); y < r.end(); ++y) {
      taps(y, ptrs.data());
      for (int co = 0; co < L.cout; ++co) outs[co] = out->row(co, y);
      kern.conv_row(ConvRow{ptrs.data(), k_count, L.weights.data(), L.co_stride, L.bias.data(),
                            L.cout, w, L.relu, outs.data()});
      for (int co = 0; co < L.cout; ++co) ZeroRowTail(out, co, y);
    }
  });
}

// A 3×3 convolution, padding 1, stride 1, over the channels of `ins` in order (a concat).
void Conv3(const Layer& L, std::initializer_list<const Tensor*> ins, Tensor* out) {
  const Tensor& first = **ins.begin();
  ConvRows(L, first.h, first.w, out, [&](int y, const float** ptrs) {
    for (const Tensor* t : ins) {
      for (int ci = 0; ci < t->c; ++ci) {
        const float* p = t->plane(ci);
        for (int ky = 0; ky < 3; ++ky) {
          for (int kx = 0; kx < 3; ++kx) {
            *ptrs++ = p + static_cast<size_t>(y + ky) * t->stride + kx;
          }
        }
      }
    }
  });
}

// The even and odd columns of `in`'s padded planes (border included), so that a stride-2 tap
// reads contiguous values.
void Deinterleave(const Tensor& in, Tensor* even, Tensor* odd) {
  even->Reshape(in.c, in.h, in.w / 2);
  odd->Reshape(in.c, in.h, in.w / 2);
  const int rows = in.h + 2;
  tbb::parallel_for(0, in.c, [&](int ch) {
    const float* p = in.plane(ch);
    float* e = even->plane(ch);
    float* o = odd->plane(ch);
    for (int r = 0; r < rows; ++r) {
      const float* src = p + static_cast<size_t>(r) * in.stride;
      float* de = e + static_cast<size_t>(r) * even->stride;
      float* dd = o + static_cast<size_t>(r) * odd->stride;
      const int pairs = std::min(even->stride, in.stride / 2);  // in.stride is even
      for (int j = 0; j < pairs; ++j) {
        de[j] = src[2 * j];
        dd[j] = src[2 * j + 1];
      }
      std::fill(de + pairs, de + even->stride, 0.0f);
      std::fill(dd + pairs, dd + odd->stride, 0.0f);
    }
  });
}

// A 3×3 convolution, padding 1, stride 2, of `in` (deinterleaved into even / odd first).
void Conv3Stride2(const Layer& L, const Tensor& in, Tensor* even, Tensor* odd, Tensor* out) {
  Deinterleave(in, even, odd);
  ConvRows(L, in.h / 2, in.w / 2, out, [&](int y, const float** ptrs) {
    for (int ci = 0; ci < in.c; ++ci) {
      for (int ky = 0; ky < 3; ++ky) {
        const size_t row = static_cast<size_t>(2 * y + ky) * even->stride;
        *ptrs++ = even->plane(ci) + row;      // padded column 2x
        *ptrs++ = odd->plane(ci) + row;       // 2x + 1
        *ptrs++ = even->plane(ci) + row + 1;  // 2x + 2
      }
    }
  });
}

// A 2×2 transposed convolution, stride 2: each input pixel's four output pixels are a 1×1
// convolution each, interleaved into the output rows.
void Deconv2(const Layer& L, const Tensor& in, Tensor* out) {
  const int h = in.h, w = in.w;
  out->Reshape(L.cout, 2 * h, 2 * w);
  const ConvKernels& kern = ActiveConvKernels();
  const int tmp_stride = RoundUp(w, kMaxConvChunk);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& r) {
    std::vector<const float*> taps(L.cin);
    std::vector<float> tmp(static_cast<size_t>(2) * L.cout * tmp_stride);
    std::vector<float*> outs(static_cast<size_t>(2) * L.cout);
    for (int i = 0; i < 2 * L.cout; ++i) outs[i] = tmp.data() + static_cast<size_t>(i) * tmp_stride;
    for (int y = r.begin(); y < r.end(); ++y) {
      for (int ci = 0; ci < L.cin; ++ci) taps[ci] = in.row(ci, y);
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const float* wts =
              L.weights.data() + static_cast<size_t>(dy * 2 + dx) * L.cin * L.co_stride;
          kern.conv_row(ConvRow{taps.data(), L.cin, wts, L.co_stride, L.bias.data(), L.cout, w,
                                false, outs.data() + dx * L.cout});
        }
        for (int co = 0; co < L.cout; ++co) {
          const float* t0 = outs[co];
          const float* t1 = outs[L.cout + co];
          float* o = out->row(co, 2 * y + dy);
          for (int x = 0; x < w; ++x) {
            o[2 * x] = t0[x];
            o[2 * x + 1] = t1[x];
          }
        }
      }
    }
  });
}

// The 1×1 head and the output transform, into `o`.
void Head(const Layer& L, const Tensor& in, GraspnessNetworkOutput* o) {
  const int h = in.h, w = in.w;
  const ConvKernels& kern = ActiveConvKernels();
  const int tmp_stride = RoundUp(w, kMaxConvChunk);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& r) {
    std::vector<const float*> taps(L.cin);
    std::vector<float> tmp(static_cast<size_t>(3) * tmp_stride);
    float* outs[3] = {tmp.data(), tmp.data() + tmp_stride, tmp.data() + 2 * tmp_stride};
    for (int y = r.begin(); y < r.end(); ++y) {
      for (int ci = 0; ci < L.cin; ++ci) taps[ci] = in.row(ci, y);
      kern.conv_row(ConvRow{taps.data(), L.cin, L.weights.data(), L.co_stride, L.bias.data(), 3, w,
                            false, outs});
      const size_t at = static_cast<size_t>(y) * w;
      kern.head_output(outs[0], outs[1], outs[2], w, o->graspness.data() + at,
                       o->objectness.data() + at);
    }
  });
}

// ---- Reading the network ----

// The layer kinds of the architecture (their place in the trunk decides how Run applies them).
enum class Kind { kConv3, kConv3Stride2, kConv1, kDeconv2 };

std::string Shape(const cv::Mat& m) {
  std::string s;
  for (int d = 0; d < m.dims; ++d) absl::StrAppend(&s, d > 0 ? "x" : "", m.size[d]);
  return s;
}

bool Is(const std::vector<size_t>& v, size_t a, size_t b) {
  return v.size() == 2 && v[0] == a && v[1] == b;
}

// The convolution layer `l` as a Layer of `kind` with cin inputs, or NotFound naming it.
absl::StatusOr<std::unique_ptr<Layer>> ReadConv(const cv::Ptr<cv::dnn::Layer>& l, Kind kind,
                                                int cin) {
  auto c = l.dynamicCast<cv::dnn::BaseConvolutionLayer>();
  const bool deconv = kind == Kind::kDeconv2;
  const char* want_type = deconv ? "Deconvolution" : "Convolution";
  if (c.empty() || l->type != want_type || l->blobs.empty() || l->blobs[0].dims != 4 ||
      l->blobs[0].type() != CV_32F) {
    return absl::NotFoundError(absl::StrCat("layer ", l->name, " (", l->type, ") is not a ",
                                            want_type, " with float weights"));
  }
  const size_t k = kind == Kind::kConv1 ? 1 : deconv ? 2 : 3;
  const size_t s = kind == Kind::kConv3Stride2 || deconv ? 2 : 1;
  const size_t pad = kind == Kind::kConv3 || kind == Kind::kConv3Stride2 ? 1 : 0;
  const bool pads_ok = c->pads_begin.size() == 2 && c->pads_end.size() == 2 &&
                       c->pads_begin[0] == pad && c->pads_begin[1] == pad &&
                       c->pads_end[0] == pad && c->pads_end[1] == pad;
  const bool adjust_ok =
      c->adjust_pads.empty() ||
      std::all_of(c->adjust_pads.begin(), c->adjust_pads.end(), [](size_t a) { return a == 0; });
  const bool dil_ok = c->dilations.empty() || Is(c->dilations, 1, 1);
  if (!Is(c->kernel_size, k, k) || !Is(c->strides, s, s) || !pads_ok || !adjust_ok || !dil_ok) {
    return absl::NotFoundError(absl::StrCat(
        "layer ", l->name, ": kernel, stride or padding is not ", k, "x", k, "/", s, " pad ", pad));
  }
  const cv::Mat& wm = l->blobs[0];
  // Convolution weights are cout × cin × k × k; transposed ones cin × cout × k × k.
  const int cout = deconv ? wm.size[1] : wm.size[0];
  const int wcin = deconv ? wm.size[0] : wm.size[1];
  if (wcin != cin || wm.size[2] != static_cast<int>(k) || wm.size[3] != static_cast<int>(k) ||
      cout <= 0 || cout > 1024 || (deconv && c->numOutput != cout)) {
    return absl::NotFoundError(
        absl::StrCat("layer ", l->name, ": weights ", Shape(wm), " for ", cin, " input channels"));
  }
  auto L = std::make_unique<Layer>();
  L->cin = cin;
  L->cout = cout;
  L->co_stride = RoundUp(cout, kConvCoBlock);
  L->bias.assign(L->co_stride, 0.0f);
  if (l->blobs.size() >= 2) {
    const cv::Mat& b = l->blobs[1];
    if (b.type() != CV_32F || b.total() != static_cast<size_t>(cout)) {
      return absl::NotFoundError(absl::StrCat("layer ", l->name, ": bias ", Shape(b)));
    }
    std::copy_n(b.ptr<float>(), cout, L->bias.data());
  }
  const float* src = wm.ptr<float>();
  const int kk = static_cast<int>(k * k);
  if (deconv) {
    L->weights.assign(static_cast<size_t>(4) * cin * L->co_stride, 0.0f);
    for (int ci = 0; ci < cin; ++ci) {
      for (int co = 0; co < cout; ++co) {
        for (int d = 0; d < 4; ++d) {
          L->weights[(static_cast<size_t>(d) * cin + ci) * L->co_stride + co] =
              src[(static_cast<size_t>(ci) * cout + co) * 4 + d];
        }
      }
    }
  } else {
    L->weights.assign(static_cast<size_t>(cin) * kk * L->co_stride, 0.0f);
    for (int co = 0; co < cout; ++co) {
      for (int t = 0; t < cin * kk; ++t) {
        L->weights[static_cast<size_t>(t) * L->co_stride + co] =
            src[static_cast<size_t>(co) * cin * kk + t];
      }
    }
  }
  return L;
}

bool IsPlainRelu(const cv::Ptr<cv::dnn::Layer>& l) {
  auto r = l.dynamicCast<cv::dnn::ReLULayer>();
  return l->type == "ReLU" && !r.empty() && r->negativeSlope == 0.0f;
}

}  // namespace

UnetRuntime::UnetRuntime() : pool_(std::make_unique<WorkspacePool>()) {}
UnetRuntime::~UnetRuntime() = default;

absl::StatusOr<std::unique_ptr<UnetRuntime>> UnetRuntime::FromOnnx(const std::string& onnx_bytes) {
  NGF_ASSIGN_OR_RETURN(cv::dnn::Net net, ReadOnnxNet(onnx_bytes));
  std::vector<cv::Ptr<cv::dnn::Layer>> layers;
  for (const std::string& name : net.getLayerNames()) layers.push_back(net.getLayer(name));
  // The trunk's layers in OpenCV's order (the tail after the head, the output transform, is
  // checked by the caller's probe run against OpenCV DNN).
  using K = Kind;
  struct Step {
    char what;  // 'c' convolution, 'r' ReLU, 'u' transposed convolution, 'j' concat
    K kind;
    int width;  // index into widths of the output channels (-1: the head's 3)
  };
  const Step steps[] = {
      {'c', K::kConv3, 0},        {'r', K::kConv3, 0}, {'c', K::kConv3, 0},   {'r', K::kConv3, 0},
      {'c', K::kConv3Stride2, 1}, {'r', K::kConv3, 1}, {'c', K::kConv3, 1},   {'r', K::kConv3, 1},
      {'c', K::kConv3Stride2, 2}, {'r', K::kConv3, 2}, {'c', K::kConv3, 2},   {'r', K::kConv3, 2},
      {'c', K::kConv3, 2},        {'r', K::kConv3, 2}, {'u', K::kDeconv2, 1}, {'j', K::kConv3, 1},
      {'c', K::kConv3, 1},        {'r', K::kConv3, 1}, {'u', K::kDeconv2, 0}, {'j', K::kConv3, 0},
      {'c', K::kConv3, 0},        {'r', K::kConv3, 0}, {'c', K::kConv1, -1},
  };
  if (layers.size() < std::size(steps)) {
    return absl::NotFoundError(absl::StrCat(layers.size(), " layers: not ngf's U-Net"));
  }
  std::unique_ptr<UnetRuntime> rt(new UnetRuntime());
  rt->widths_ = {0, 0, 0};
  int channels = kGraspnessInputChannels;
  // The skips' sources: the ReLUs at the ends of e0 and e1.
  const std::string skip[2] = {layers[3]->name, layers[7]->name};
  for (size_t i = 0; i < std::size(steps); ++i) {
    const Step& st = steps[i];
    const cv::Ptr<cv::dnn::Layer>& l = layers[i];
    if (st.what == 'r') {
      if (!IsPlainRelu(l)) {
        return absl::NotFoundError(
            absl::StrCat("layer ", l->name, " (", l->type, ") is not a plain ReLU"));
      }
      continue;
    }
    if (st.what == 'j') {
      const auto inputs = net.getLayerInputs(net.getLayerId(l->name));
      const std::string& want_skip = skip[st.width];
      if (l->type != "Concat" || inputs.size() != 2 || inputs[0]->name != layers[i - 1]->name ||
          inputs[1]->name != want_skip) {
        return absl::NotFoundError(absl::StrCat("layer ", l->name, " (", l->type,
                                                ") is not the concat of the decoder's skip"));
      }
      channels *= 2;
      continue;
    }
    NGF_ASSIGN_OR_RETURN(std::unique_ptr<Layer> L, ReadConv(l, st.kind, channels));
    L->relu = i + 1 < std::size(steps) && steps[i + 1].what == 'r';
    if (st.width >= 0) {
      int& w = rt->widths_[st.width];
      if (w == 0) w = L->cout;
      if (L->cout != w) {
        return absl::NotFoundError(
            absl::StrCat("layer ", l->name, ": ", L->cout, " outputs where the level has ", w));
      }
    } else if (L->cout != 3) {
      return absl::NotFoundError(absl::StrCat("head ", l->name, ": ", L->cout, " outputs, not 3"));
    }
    channels = L->cout;
    rt->layers_.push_back(std::move(L));
  }
  return rt;
}

GraspnessNetworkOutput UnetRuntime::Run(const std::vector<float>& planes, int width,
                                        int height) const {
  std::unique_ptr<Workspace> ws = pool_->Acquire(width, height);
  ws->width = width;
  ws->height = height;
  ws->x.Reshape(kGraspnessInputChannels, height, width);
  for (int c = 0; c < kGraspnessInputChannels; ++c) {
    for (int y = 0; y < height; ++y) {
      std::copy_n(planes.data() + (static_cast<size_t>(c) * height + y) * width, width,
                  ws->x.row(c, y));
    }
  }
  const auto& L = layers_;
  Conv3(*L[0], {&ws->x}, &ws->e0a);
  Conv3(*L[1], {&ws->e0a}, &ws->e0);
  Conv3Stride2(*L[2], ws->e0, &ws->e0_even, &ws->e0_odd, &ws->e1a);
  Conv3(*L[3], {&ws->e1a}, &ws->e1);
  Conv3Stride2(*L[4], ws->e1, &ws->e1_even, &ws->e1_odd, &ws->e2a);
  Conv3(*L[5], {&ws->e2a}, &ws->e2b);
  Conv3(*L[6], {&ws->e2b}, &ws->e2);
  Deconv2(*L[7], ws->e2, &ws->u1);
  Conv3(*L[8], {&ws->u1, &ws->e1}, &ws->d1);
  Deconv2(*L[9], ws->d1, &ws->u0);
  Conv3(*L[10], {&ws->u0, &ws->e0}, &ws->d0);
  GraspnessNetworkOutput o;
  o.width = width;
  o.height = height;
  o.graspness.resize(static_cast<size_t>(width) * height);
  o.objectness.resize(static_cast<size_t>(width) * height);
  Head(*L[11], ws->d0, &o);
  pool_->Release(std::move(ws));
  return o;
}

}  // namespace ngf::graspness::internal
