cmake_minimum_required(VERSION 3.25)
project(mhbs VERSION 0.1.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MHBS_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(MHBS_OPENMP "Use OpenMP in the DEM force loop" ON)
option(MHBS_TESTS "Build the doctest suite" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(MhbsDependencies)

add_compile_options(-Wall -Wextra)
if(MHBS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

file(GLOB_RECURSE MHBS_LIB_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/dem/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/fluid/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/coupling/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/scenes/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/analysis/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/campaign/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp)

add_library(mhbs_lib STATIC ${MHBS_LIB_SOURCES})
set_target_properties(mhbs_lib PROPERTIES OUTPUT_NAME mhbs)
target_include_directories(mhbs_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(mhbs_lib PUBLIC MHBS_VERSION="${PROJECT_VERSION}"
                           MHBS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(mhbs_lib PUBLIC
  SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::nvecserial SUNDIALS::sunmatrixsparse
  SUNDIALS::sunlinsolklu SUNDIALS::KLU
  Eigen3::Eigen GSL::gsl tomlplusplus::tomlplusplus CLI11::CLI11)
if(MHBS_OPENMP)
  target_link_libraries(mhbs_lib PUBLIC OpenMP::OpenMP_CXX)
  target_compile_definitions(mhbs_lib PUBLIC MHBS_HAVE_OPENMP=1)
endif()

add_executable(mhbs src/app/main.cpp)
target_link_libraries(mhbs PRIVATE mhbs_lib)

if(MHBS_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
