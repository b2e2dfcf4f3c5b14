add_library(hdrfilm SHARED
  color.cpp
  display.cpp
  dither.cpp
  imageio.cpp
  nonfinite.cpp
  tool.cpp
)
add_library(hdrfilm::hdrfilm ALIAS hdrfilm)
target_include_directories(hdrfilm PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hdrfilm PUBLIC OpenImageIO::OpenImageIO OpenColorIO::OpenColorIO
                                     Threads::Threads)
target_compile_definitions(hdrfilm PRIVATE
  HDRFILM_VERSION="${PROJECT_VERSION}"
  HDRFILM_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/hdrfilm")
set_target_properties(hdrfilm PROPERTIES VERSION ${PROJECT_VERSION}
                                         SOVERSION ${PROJECT_VERSION_MAJOR})

install(TARGETS hdrfilm EXPORT hdrfilmTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/hdrfilm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
