# roomcast_motion: block-matching motion engine, feature selection and rotation tracking
# of the handheld. Pure computation on images: depends on OpenCV (core, imgproc) alone.
file(GLOB ROOMCAST_MOTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(roomcast_motion STATIC ${ROOMCAST_MOTION_SOURCES})
target_include_directories(roomcast_motion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(roomcast_motion SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(roomcast_motion PUBLIC opencv_core opencv_imgproc)
set_target_properties(roomcast_motion PROPERTIES POSITION_INDEPENDENT_CODE ON)
