# Work-arounds for the CMake package files of Debian 12 (bookworm).
#
# 1. OpenImageIO 2.4.7's exported target lists /usr/include/opencv4 in its
#    INTERFACE_INCLUDE_DIRECTORIES, although OpenCV is only an optional
#    dependency.  CMake refuses to generate when an imported target names a
#    directory that does not exist, so drop it when it is absent.
# 2. OpenColorIO 2.1.2 installs its config in /usr/share/cmake/, but the file
#    computes its prefix as if it lived in /usr/lib/<arch>/cmake/OpenColorIO/,
#    four levels up from itself: from /usr/share/cmake that gives "/", so the
#    target points at /include and /lib/<arch>.  Point it back at /usr.  When
#    no config is found at all, fall back to pkg-config.

function(hdrfilm_fix_oiio_includes)
  foreach(tgt OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
    if(NOT TARGET ${tgt})
      continue()
    endif()
    foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
      get_target_property(dirs ${tgt} ${prop})
      if(NOT dirs)
        continue()
      endif()
      set(kept "")
      foreach(d IN LISTS dirs)
        if(EXISTS "${d}")
          list(APPEND kept "${d}")
        endif()
      endforeach()
      set_target_properties(${tgt} PROPERTIES ${prop} "${kept}")
    endforeach()
  endforeach()
endfunction()

function(hdrfilm_find_ocio)
  find_package(OpenColorIO CONFIG QUIET PATHS /usr/share/cmake)
  if(TARGET OpenColorIO::OpenColorIO)
    get_target_property(inc OpenColorIO::OpenColorIO INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT EXISTS "${inc}/OpenColorIO/OpenColorIO.h")
      set_target_properties(OpenColorIO::OpenColorIO PROPERTIES
        INTERFACE_INCLUDE_DIRECTORIES "/usr/include")
    endif()
    get_target_property(loc OpenColorIO::OpenColorIO IMPORTED_LOCATION_RELEASE)
    if(loc AND NOT EXISTS "${loc}")
      get_filename_component(name "${loc}" NAME)
      find_library(HDRFILM_OCIO_LIB NAMES ${name} OpenColorIO REQUIRED)
      set_target_properties(OpenColorIO::OpenColorIO PROPERTIES
        IMPORTED_LOCATION_RELEASE "${HDRFILM_OCIO_LIB}")
    endif()
  else()
    find_package(PkgConfig REQUIRED)
    pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)
    add_library(OpenColorIO::OpenColorIO INTERFACE IMPORTED GLOBAL)
    target_link_libraries(OpenColorIO::OpenColorIO INTERFACE PkgConfig::OCIO)
  endif()
endfunction()
