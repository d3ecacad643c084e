# mhbs_module(name dep...): the static library mhbs_<name> from src/<name>/*.cpp, linked to
# mhbs_<dep> for each listed module. Its sources see the headers through
# <build>/module-include/<name>/mhbs/, which holds links to include/mhbs/<name> and to the
# listed modules' folders only: an include of a module that is not listed (one above it in
# the order) is "No such file" at compile time.
set(MHBS_MODULE_INCLUDE_ROOT ${CMAKE_BINARY_DIR}/module-include)

function(mhbs_module name)
  set(root ${MHBS_MODULE_INCLUDE_ROOT}/${name}/mhbs)
  file(REMOVE_RECURSE ${root})
  file(MAKE_DIRECTORY ${root})
  foreach(m ${name} ${ARGN})
    file(CREATE_LINK ${CMAKE_SOURCE_DIR}/include/mhbs/${m} ${root}/${m} SYMBOLIC)
  endforeach()
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  add_library(mhbs_${name} STATIC ${sources})
  # PRIVATE: a module's users compile against their own folder, never this one.
  target_include_directories(mhbs_${name} PRIVATE ${MHBS_MODULE_INCLUDE_ROOT}/${name})
  foreach(m ${ARGN})
    target_link_libraries(mhbs_${name} PUBLIC mhbs_${m})
  endforeach()
endfunction()
