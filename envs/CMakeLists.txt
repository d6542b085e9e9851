add_subdirectory(core)
add_subdirectory(render)
# One folder per env family (its envs, scripted policies, overlays and register.cc); the suite
# (envs/suite) lists them.
add_subdirectory(fixture)
add_subdirectory(colon)
add_subdirectory(panda)
add_subdirectory(tissue)
add_subdirectory(oct)
add_subdirectory(suite)
