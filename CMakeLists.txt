cmake_minimum_required(VERSION 3.25)
project(surgym VERSION 0.1.0 LANGUAGES CXX)

# Release by default: training and benchmarks are meaningless in a debug build.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# AVX2 + FMA (x86-64-v3) for the learners' matrix products. The instruction set is part of the
# numeric result: reward-curve goldens are recorded for it (tests/agents/golden/).
set(SURGYM_ARCH "x86-64-v3" CACHE STRING "-march value for every target (empty: compiler default)")
if(SURGYM_ARCH STREQUAL "x86-64-v3" AND EXISTS /proc/cpuinfo)
  file(READ /proc/cpuinfo SURGYM_CPUINFO)
  if(NOT SURGYM_CPUINFO MATCHES "avx2" OR NOT SURGYM_CPUINFO MATCHES " fma" OR NOT SURGYM_CPUINFO MATCHES "bmi2")
    message(WARNING "this CPU lacks AVX2/FMA/BMI2: building for the default x86-64; reward-curve goldens will not match")
    set(SURGYM_ARCH "")
  endif()
endif()
if(SURGYM_ARCH)
  add_compile_options(-march=${SURGYM_ARCH})
endif()
# No implicit fused multiply-adds (GCC contracts C++ by default once FMA exists): our scalar
# code then gives the same bits for any -march, e.g. the committed colon presets. Eigen's
# explicit FMA kernels are unaffected.
add_compile_options(-ffp-contract=off)
# Every static library also goes into the Python module (python/), a shared object, so all code
# is position independent. -fno-semantic-interposition keeps the inlining -fPIE allowed: nothing
# interposes our symbols.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)

option(SURGYM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SURGYM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
option(SURGYM_TSAN "Build with ThreadSanitizer (preset tsan: the A3C tests)" OFF)
if(SURGYM_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(mujoco REQUIRED)
# Debian ships OpenCVConfig.cmake only in the meta package libopencv-dev, which pulls in 115
# packages (VTK, Qt, ...). We need four modules: import them from their own -dev packages.
set(OpenCV_LIBS "")
foreach(module core imgproc imgcodecs videoio)
  find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  add_library(opencv_${module} SHARED IMPORTED)
  set_target_properties(opencv_${module} PROPERTIES IMPORTED_LOCATION ${OPENCV_${module}_LIBRARY}
                        INTERFACE_INCLUDE_DIRECTORIES /usr/include/opencv4)
  list(APPEND OpenCV_LIBS opencv_${module})
endforeach()
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# Demonstration files (agents/demos): Debian's libhdf5, its C API, through pkg-config (CMake's
# FindHDF5 would need the C language enabled for its probe).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)
find_package(GTest REQUIRED)
# The Python module is built for Debian's python3 (it has numpy), not whichever python3 is first
# on PATH.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python interpreter the module is for")
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)
# Where the module and the package's files land (python/CMakeLists.txt); the tests and the
# Python benchmark import it from here.
set(SURGYM_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)

# Warnings for our own code only (applied per target, never to imported ones).
set(SURGYM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
function(surgym_target name)
  target_compile_options(${name} PRIVATE ${SURGYM_WARNINGS})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

add_subdirectory(common)
add_subdirectory(envs)
add_subdirectory(agents)
add_subdirectory(benchmarks)
add_subdirectory(tools)
add_subdirectory(python)

enable_testing()
add_subdirectory(tests)
