# The engine's layering (DESIGN §2), checked on the sources: a module's sources and headers
# include only headers of itself and of the modules it may use (NGF_DEPS_<module> in
# engine/CMakeLists.txt), public ("ngf/<module>/…") or internal ("<module>/…" under
# engine/src). Run by ctest:
#   cmake -DENGINE_DIR=… -DMODULES="core;io;…" -DDEPS_core="" -DDEPS_io="core" … -P check_layering.cmake
cmake_minimum_required(VERSION 3.22)  # IN_LIST in script mode
set(violations 0)
set(files_checked 0)
foreach(m ${MODULES})
  set(allowed ${m} ${DEPS_${m}})
  file(GLOB_RECURSE files ${ENGINE_DIR}/src/${m}/*.cc ${ENGINE_DIR}/src/${m}/*.h
       ${ENGINE_DIR}/include/ngf/${m}/*.h)
  foreach(f ${files})
    math(EXPR files_checked "${files_checked} + 1")
    file(STRINGS ${f} lines REGEX "^#include \"")
    foreach(line ${lines})
      string(REGEX MATCH "^#include \"(ngf/)?([a-z_]+)/" match "${line}")
      if(NOT match)
        continue()
      endif()
      set(target ${CMAKE_MATCH_2})
      if(NOT target IN_LIST MODULES)
        continue()  # not an engine module (absl/, tbb/, …)
      endif()
      if(NOT target IN_LIST allowed)
        file(RELATIVE_PATH rel ${ENGINE_DIR} ${f})
        message(SEND_ERROR "layering: ${rel} (module ${m}) includes ${target}: ${line}"
                           " (${m} may use: ${DEPS_${m}})")
        math(EXPR violations "${violations} + 1")
      endif()
    endforeach()
  endforeach()
endforeach()
if(violations GREATER 0)
  message(FATAL_ERROR "layering: ${violations} include(s) across the module layers")
endif()
message(STATUS "layering: ${files_checked} engine files include only their own and lower modules")
