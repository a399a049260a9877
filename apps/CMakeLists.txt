add_subdirectory(walkthrough)
add_subdirectory(bench)
