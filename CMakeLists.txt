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
# ocio/aces/: the ACES configs behind the ocio:// names (lib/color.cpp).
file(COPY ocio DESTINATION ${PROJECT_BINARY_DIR}/${HDRFILM_DATADIR} PATTERN generate EXCLUDE)
file(GLOB HDRFILM_OCIO_FILES ocio/*.ocio ocio/aces/*.ocio ocio/aces/LICENSE)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${HDRFILM_OCIO_FILES})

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

install(DIRECTORY ocio DESTINATION ${HDRFILM_DATADIR} PATTERN generate EXCLUDE)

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

# Manual pages, generated from each tool's --help by help2man
# (scripts/make-man, docs/man/*.h2m), and bash completion.
find_program(HELP2MAN help2man)
set(HDRFILM_TOOLS hdrfilter hdrbloom hdrtonemap hdrgamma hdrdither)
set(HDRFILM_MANDIR ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_MANDIR})
if(HELP2MAN)
  set(pages)
  foreach(tool ${HDRFILM_TOOLS})
    set(page ${HDRFILM_MANDIR}/man1/${tool}.1)
    add_custom_command(OUTPUT ${page}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${HDRFILM_MANDIR}/man1
      COMMAND ${PROJECT_SOURCE_DIR}/scripts/make-man $<TARGET_FILE:${tool}>
              ${PROJECT_SOURCE_DIR}/docs/man ${page}
      DEPENDS ${tool} scripts/make-man docs/man/${tool}.h2m docs/man/common.h2m
      COMMENT "Manual page ${tool}(1)" VERBATIM)
    list(APPEND pages ${page})
  endforeach()
  add_custom_command(OUTPUT ${HDRFILM_MANDIR}/man7/hdrfilm.7
    COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/docs/man/hdrfilm.7
            ${HDRFILM_MANDIR}/man7/hdrfilm.7
    DEPENDS docs/man/hdrfilm.7 VERBATIM)
  add_custom_target(man ALL DEPENDS ${pages} ${HDRFILM_MANDIR}/man7/hdrfilm.7)
  install(DIRECTORY ${HDRFILM_MANDIR}/man1 ${HDRFILM_MANDIR}/man7 DESTINATION ${CMAKE_INSTALL_MANDIR})
else()
  message(WARNING "help2man not found (scripts/install-deps installs it): no manual pages")
endif()
foreach(tool ${HDRFILM_TOOLS})
  install(FILES scripts/bash-completion/hdrfilm RENAME ${tool}
          DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
endforeach()
