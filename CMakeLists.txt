cmake_minimum_required(VERSION 3.18)
project(hdrfilm VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

include(GNUInstallDirs)
include(cmake/DebianWorkarounds.cmake)
include(cmake/Sanitize.cmake)

find_package(OpenImageIO 2.4 CONFIG REQUIRED)
hdrfilm_fix_oiio_includes()
hdrfilm_find_ocio()
find_package(Threads REQUIRED)

# Build tree mirrors the install tree (bin/, lib/, share/hdrfilm/ocio/), so a
# tool finds its OCIO config at <exe>/../share/hdrfilm/ocio in both.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(HDRFILM_DATADIR ${CMAKE_INSTALL_DATADIR}/hdrfilm)
file(COPY ocio DESTINATION ${PROJECT_BINARY_DIR}/${HDRFILM_DATADIR})
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ocio/config.ocio)

add_compile_options(-Wall -Wextra)
# Installed tools find libhdrfilm beside them, wherever PREFIX is.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

add_subdirectory(lib)
add_subdirectory(apps)
add_subdirectory(bench)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

install(DIRECTORY ocio DESTINATION ${HDRFILM_DATADIR})

include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/hdrfilmConfig.cmake.in
  ${PROJECT_BINARY_DIR}/hdrfilmConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hdrfilm
  PATH_VARS HDRFILM_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hdrfilmConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/hdrfilmConfig.cmake
              ${PROJECT_BINARY_DIR}/hdrfilmConfigVersion.cmake
              cmake/DebianWorkarounds.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hdrfilm)
install(EXPORT hdrfilmTargets NAMESPACE hdrfilm::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hdrfilm)
