# lobe::ui: the Qt6 Widgets of lobe-studio (README.md, "Layout"): dock panels, views, the
# document they observe and the undo commands that edit it. It drives core and
# gpu through signals and a worker thread and never blocks the event loop.
set(CMAKE_AUTOMOC ON)
set(CMAKE_AUTORCC ON)
file(GLOB_RECURSE LOBE_UI_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/*.h
     ${CMAKE_CURRENT_SOURCE_DIR}/include/*.h ${CMAKE_CURRENT_SOURCE_DIR}/*.qrc)
add_library(lobe_ui STATIC ${LOBE_UI_SOURCES})
add_library(lobe::ui ALIAS lobe_ui)
target_include_directories(lobe_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                   PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(lobe_ui
  PUBLIC lobe::core lobe::gpu Qt6::Widgets Qt6::OpenGLWidgets Qt6::Charts Qt6::Svg
  PRIVATE lobe::warnings OpenImageIO::OpenImageIO)
