# A standalone controller project against an INSTALLED gaitsynth (issue 7):
#   cmake -S examples/controller -B build-controller -DCMAKE_PREFIX_PATH=<gaitsynth prefix>
#   cmake --build build-controller && build-controller/gaitsynth_controller
cmake_minimum_required(VERSION 3.20)
project(gaitsynth_controller LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(gaitsynth 0.1 REQUIRED COMPONENTS runtime)
message(STATUS "gaitsynth ${gaitsynth_VERSION} from ${gaitsynth_DIR}; data in ${GAITSYNTH_DATA_DIR}")

add_executable(gaitsynth_controller controller.cc)
target_link_libraries(gaitsynth_controller PRIVATE gaitsynth::runtime)
target_compile_options(gaitsynth_controller PRIVATE -Wall -Wextra)
# GAITSYNTH_DEFAULT_CONFIG / GAITSYNTH_DEFAULT_MODEL: the installed config and model
gaitsynth_add_default_paths(gaitsynth_controller)
