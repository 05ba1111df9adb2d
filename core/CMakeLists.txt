# lobe::core: the BTF data model, the SRBF model, the fitting engine, metrics and I/O.
# No Qt and no GL here (README.md, "Layout"). Sources are picked up per layer folder.
find_package(PkgConfig REQUIRED)
# Cairo draws `lobe report`'s plots onto SVG and PNG (metrics/ErrorTimePlotDrawing.cpp).
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

file(GLOB_RECURSE LOBE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(lobe_core STATIC ${LOBE_CORE_SOURCES})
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
