# The blue-noise mask is made once, at build time.
add_executable(gen_blue_noise gen_blue_noise.cpp blue_noise.cpp)
target_include_directories(gen_blue_noise PRIVATE include)
set_target_properties(gen_blue_noise PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/blue_noise_table.inc
  COMMAND gen_blue_noise ${CMAKE_CURRENT_BINARY_DIR}/blue_noise_table.inc
  DEPENDS gen_blue_noise
  COMMENT "Making the blue-noise mask")

add_library(hdrfilm SHARED
  ${CMAKE_CURRENT_BINARY_DIR}/blue_noise_table.inc
  algo.cpp
  bloom/auto.cpp
  bloom/bloom.cpp
  bloom/direct.cpp
  bloom/fast.cpp
  bloom/fft.cpp
  blue_noise.cpp
  channels.cpp
  color.cpp
  curve_table.cpp
  deflate_literals.cpp
  display.cpp
  exr_decode.cpp
  exr_pipe.cpp
  dither.cpp
  film.cpp
  film_frames.cpp
  frameloop.cpp
  filters.cpp
  framestream.cpp
  imageio.cpp
  inputcheck.cpp
  memory.cpp
  nonfinite.cpp
  options.cpp
  png_encode.cpp
  samples.cpp
  sequence.cpp
  tool.cpp
  tonemap/adapt.cpp
  tonemap/blur.cpp
  tonemap/common.cpp
  tonemap/drago03.cpp
  tonemap/durand02.cpp
  tonemap/highcontrast.cpp
  tonemap/linear.cpp
  tonemap/maxwhite.cpp
  tonemap/nonlinear.cpp
  tonemap/reinhard02.cpp
  tonemap/reinhard02_local.cpp
  tonemap/shot.cpp
  tonemap/contrast.cpp
  tonemap/ward97.cpp
)
add_library(hdrfilm::hdrfilm ALIAS hdrfilm)
# A sanitized library needs its runtime loaded first in every program that
# links it: find_package(hdrfilm) users of such a build get the flag too.
if(HDRFILM_SANITIZE)
  target_link_options(hdrfilm INTERFACE -fsanitize=${HDRFILM_SANITIZE})
endif()
target_include_directories(hdrfilm PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(hdrfilm PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
# KISS FFT (BSD, Debian's libkissfft-dev) for hdrbloom: its C++ template
# kissfft.hh, header-only, in double.  (The compiled library Debian ships is
# float only.)
find_path(KISSFFT_INCLUDE_DIR kissfft.hh PATH_SUFFIXES kissfft REQUIRED)
target_include_directories(hdrfilm SYSTEM PRIVATE ${KISSFFT_INCLUDE_DIR})
target_link_libraries(hdrfilm PUBLIC OpenImageIO::OpenImageIO OpenColorIO::OpenColorIO
                                     Threads::Threads)
# nlohmann-json (MIT, Debian's nlohmann-json3-dev, header-only): the
# statistics files of hdrtonemap (tonemap/common.cpp).
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(hdrfilm PRIVATE nlohmann_json::nlohmann_json)
# zlib (Debian's zlib1g-dev) for PNG files deflated on every thread
# (png_encode.cpp): OIIO and libpng deflate on one thread.
find_package(ZLIB REQUIRED)
target_link_libraries(hdrfilm PRIVATE ZLIB::ZLIB)
# libdeflate (MIT, Debian's libdeflate-dev) inflates ZIP-compressed OpenEXR
# twice as fast as the zlib OpenEXR 3.1 uses (exr_decode.h).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
target_link_libraries(hdrfilm PRIVATE PkgConfig::LIBDEFLATE)
target_compile_definitions(hdrfilm PRIVATE
  HDRFILM_VERSION="${PROJECT_VERSION}"
  HDRFILM_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/hdrfilm")
set_target_properties(hdrfilm PROPERTIES VERSION ${PROJECT_VERSION}
                                         SOVERSION ${PROJECT_VERSION_MAJOR})

install(TARGETS hdrfilm EXPORT hdrfilmTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/hdrfilm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
