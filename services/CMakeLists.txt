# One folder per program: a node class wiring common/ to topics, and a thin main.
add_subdirectory(ping)
