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

option(SURGYM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SURGYM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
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
find_package(GTest REQUIRED)

# Warnings for our own code only (applied per target, never to imported ones).
set(SURGYM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
function(surgym_target name)
  target_compile_options(${name} PRIVATE ${SURGYM_WARNINGS})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
endfunction()

add_subdirectory(envs)
add_subdirectory(tests/fixture)
add_subdirectory(benchmarks)
add_subdirectory(tools)

enable_testing()
add_subdirectory(tests)
