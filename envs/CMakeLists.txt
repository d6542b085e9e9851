add_subdirectory(core)
add_subdirectory(render)
add_subdirectory(colon)
