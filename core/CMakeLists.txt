# lobe::core: the BTF data model, the SRBF model, the fitting engine, metrics and I/O.
# No Qt and no GL here (README.md, "Layout"). Sources are picked up per layer folder.
find_package(PkgConfig REQUIRED)
# Cairo draws `lobe report`'s plots onto SVG and PNG (metrics/ErrorTimePlotDrawing.cpp).
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

# The templates of an export's READMEs (resources/export/*.md.in) and the engine import
# scripts an export copies (resources/export/engines/), embedded at build time.
set(LOBE_EXPORT_TEMPLATE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/resources/export)
file(GLOB_RECURSE LOBE_EXPORT_TEMPLATES CONFIGURE_DEPENDS ${LOBE_EXPORT_TEMPLATE_DIR}/*.md.in
     ${LOBE_EXPORT_TEMPLATE_DIR}/*.cs ${LOBE_EXPORT_TEMPLATE_DIR}/*.py ${LOBE_EXPORT_TEMPLATE_DIR}/*.gd)
set(LOBE_EMBEDDED_TEMPLATES ${CMAKE_CURRENT_BINARY_DIR}/EmbeddedExportTemplates.cpp)
add_custom_command(
  OUTPUT ${LOBE_EMBEDDED_TEMPLATES}
  COMMAND ${CMAKE_COMMAND} -DTEMPLATE_DIR=${LOBE_EXPORT_TEMPLATE_DIR}
          -DHEADER=${CMAKE_CURRENT_SOURCE_DIR}/src/export/ExportTemplates.h
          -DOUTPUT=${LOBE_EMBEDDED_TEMPLATES}
          -P ${CMAKE_SOURCE_DIR}/cmake/EmbedExportTemplates.cmake
  DEPENDS ${LOBE_EXPORT_TEMPLATES} ${CMAKE_SOURCE_DIR}/cmake/EmbedExportTemplates.cmake
          ${CMAKE_SOURCE_DIR}/cmake/EmbedFiles.cmake
  COMMENT "Embedding core/resources/export/")

file(GLOB_RECURSE LOBE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(lobe_core STATIC ${LOBE_CORE_SOURCES} ${LOBE_EMBEDDED_TEMPLATES})
add_library(lobe::core ALIAS lobe_core)
target_include_directories(lobe_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(lobe_core PUBLIC LOBE_VERSION="${PROJECT_VERSION}")
target_link_libraries(lobe_core
  PUBLIC Eigen3::Eigen TBB::tbb Imath::Imath nlohmann_json::nlohmann_json lobe::arch
  PRIVATE OpenImageIO::OpenImageIO LBFGSB::LBFGSB PkgConfig::CAIRO lobe::warnings
          Threads::Threads)
# `#pragma omp simd` lets the compiler vectorise the float reductions of the
# sample loops without -ffast-math; no OpenMP runtime is used.
target_compile_options(lobe_core PRIVATE -fopenmp-simd)
