# Walls, servo controllers, membrane (owned by the boundary engineer). Minimal placeholder from
# the build helper until the first boundary/*.cpp lands: turn it into
#   add_library(kdem_boundary walls.cpp ...)  with the same alias, include dirs and links.
add_library(kdem_boundary INTERFACE)
add_library(kdem::boundary ALIAS kdem_boundary)
target_link_libraries(kdem_boundary INTERFACE kdem::contact)
