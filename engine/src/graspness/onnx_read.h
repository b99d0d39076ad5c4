// OpenCV DNN's ONNX importer behind a Status: every exception it throws becomes an error
// (internal to graspness).
#ifndef NGF_SRC_GRASPNESS_ONNX_READ_H_
#define NGF_SRC_GRASPNESS_ONNX_READ_H_

#include <exception>
#include <new>
#include <opencv2/dnn.hpp>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"

namespace ngf::graspness::internal {

// The network in `bytes` (an ONNX file's contents). InvalidArgument when OpenCV cannot read it
// (its message), ResourceExhausted when reading it asks for more memory than there is (a
// corrupt file can declare tensors of terabytes: OpenCV then throws std::bad_alloc).
inline absl::StatusOr<cv::dnn::Net> ReadOnnxNet(const std::string& bytes) {
  try {
    return cv::dnn::readNetFromONNX(bytes.data(), bytes.size());
  } catch (const cv::Exception& e) {
    return InvalidArgument("not an ONNX network OpenCV DNN can read: ", e.msg);
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError(
        "OpenCV DNN ran out of memory reading the network (a tensor or shape too large)");
  } catch (const std::exception& e) {
    return InvalidArgument("not an ONNX network OpenCV DNN can read: ", e.what());
  }
}

}  // namespace ngf::graspness::internal

#endif  // NGF_SRC_GRASPNESS_ONNX_READ_H_
