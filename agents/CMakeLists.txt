add_subdirectory(nn)
add_subdirectory(ppo)
add_subdirectory(training)
