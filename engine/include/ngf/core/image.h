// A dense row-major image with interleaved channels. Owns its pixels.
// Indexing is (u = column, v = row); at(u, v, c) is element v·width·C + u·C + c.
#ifndef NGF_CORE_IMAGE_H_
#define NGF_CORE_IMAGE_H_

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ngf {

template <typename T>
class Image {
 public:
  Image() = default;
  Image(int width, int height, int channels = 1, T fill = T())
      : width_(width),
        height_(height),
        channels_(channels),
        data_(static_cast<size_t>(width) * height * channels, fill) {}

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  size_t num_pixels() const { return static_cast<size_t>(width_) * height_; }
  bool empty() const { return data_.empty(); }

  T& at(int u, int v, int c = 0) { return data_[index(u, v, c)]; }
  const T& at(int u, int v, int c = 0) const { return data_[index(u, v, c)]; }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  std::vector<T>& vector() { return data_; }
  const std::vector<T>& vector() const { return data_; }
  T* row(int v) { return data_.data() + static_cast<size_t>(v) * width_ * channels_; }
  const T* row(int v) const { return data_.data() + static_cast<size_t>(v) * width_ * channels_; }

  bool SameShape(const Image& o) const {
    return width_ == o.width_ && height_ == o.height_ && channels_ == o.channels_;
  }
  friend bool operator==(const Image& a, const Image& b) {
    return a.SameShape(b) && a.data_ == b.data_;
  }

 private:
  size_t index(int u, int v, int c) const {
    assert(u >= 0 && u < width_ && v >= 0 && v < height_ && c >= 0 && c < channels_);
    return (static_cast<size_t>(v) * width_ + u) * channels_ + c;
  }
  int width_ = 0, height_ = 0, channels_ = 0;
  std::vector<T> data_;
};

// Depth along the optical axis in metres; 0 = no measurement.
using DepthImage = Image<float>;
// 8-bit RGB colour (3 channels, R first in memory).
using ColorImage = Image<uint8_t>;
// Per-pixel object label: 0 = background/table, k = object id + 1 (GraspNet convention).
using LabelImage = Image<uint8_t>;
// Per-pixel float quantity (graspness, weights, ...).
using FloatImage = Image<float>;

}  // namespace ngf

#endif  // NGF_CORE_IMAGE_H_
