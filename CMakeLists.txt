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
include(MhbsModules)

add_compile_options(-Wall -Wextra)
# sqrt without the errno branch (results unchanged: the same correctly rounded instruction)
add_compile_options(-fno-math-errno)
# No fused multiply-add, also where a function is compiled for AVX2/AVX-512 (the DEM's contact
# lanes): every target gives the same bits.
add_compile_options(-ffp-contract=off)
if(MHBS_SANITIZE)
  # undefined behaviour stops the test that meets it (else UBSan prints and carries on)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The modules, each linked only to those below it (design.md §1):
#   core <- models <- dem, fluid (siblings) <- coupling <- io <- analysis <- sim <- scenes <- campaign <- app
# mhbs_module() gives each module an include folder that holds only its own headers and those
# of the modules it names, so an #include against this order fails to compile.
mhbs_module(core)
target_link_libraries(mhbs_core PUBLIC tomlplusplus::tomlplusplus fmt::fmt)
target_compile_definitions(mhbs_core PUBLIC MHBS_VERSION="${PROJECT_VERSION}"
                           MHBS_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
if(MHBS_OPENMP)
  target_link_libraries(mhbs_core PUBLIC OpenMP::OpenMP_CXX)
  target_compile_definitions(mhbs_core PUBLIC MHBS_HAVE_OPENMP=1)
endif()
mhbs_module(models core)
mhbs_module(dem core models)
mhbs_module(fluid core models)
target_link_libraries(mhbs_fluid PUBLIC SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::nvecserial
                      SUNDIALS::sunmatrixsparse SUNDIALS::sunlinsolklu SUNDIALS::KLU)
mhbs_module(coupling core models dem fluid)
mhbs_module(io core models dem fluid coupling)
target_link_libraries(mhbs_io PUBLIC nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)
mhbs_module(analysis core models dem fluid coupling io)
target_link_libraries(mhbs_analysis PUBLIC GSL::gsl)
mhbs_module(sim core models dem fluid coupling io analysis)
mhbs_module(scenes core models dem fluid coupling io analysis sim)
# tools: the commands beside the scenes (bench, props), which only the command line uses
mhbs_module(tools core models dem fluid coupling io analysis sim scenes)
mhbs_module(campaign core models dem fluid coupling io analysis sim scenes)
target_link_libraries(mhbs_campaign PUBLIC ${MHBS_NLOPT_TARGET})

add_executable(mhbs src/app/main.cpp)
target_include_directories(mhbs PRIVATE ${MHBS_MODULE_INCLUDE_ROOT}/campaign ${MHBS_MODULE_INCLUDE_ROOT}/tools)
target_link_libraries(mhbs PRIVATE mhbs_campaign mhbs_tools CLI11::CLI11 fmt::fmt)

if(MHBS_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
