# Finds the OpenCV modules ngf uses from Debian's split -dev packages
# (libopencv-{core,imgproc,imgcodecs,dnn}-dev), which ship no OpenCVConfig.cmake.
# Defines the imported target ngf::opencv.
find_path(NGF_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
set(_ngf_cv_libs "")
foreach(_m core imgproc imgcodecs dnn)
  find_library(NGF_OPENCV_${_m}_LIBRARY NAMES opencv_${_m} REQUIRED)
  list(APPEND _ngf_cv_libs ${NGF_OPENCV_${_m}_LIBRARY})
endforeach()
add_library(ngf::opencv INTERFACE IMPORTED)
target_include_directories(ngf::opencv INTERFACE ${NGF_OPENCV_INCLUDE_DIR})
target_link_libraries(ngf::opencv INTERFACE ${_ngf_cv_libs})
message(STATUS "ngf: OpenCV headers in ${NGF_OPENCV_INCLUDE_DIR}")
