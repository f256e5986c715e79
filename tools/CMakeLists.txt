# The tools around a distributed run (DDS builds only), each a library the `quadsmc` command
# registers as verbs and the tests link directly.
add_subdirectory(security)
add_subdirectory(health)
add_subdirectory(launch)
add_subdirectory(record)
