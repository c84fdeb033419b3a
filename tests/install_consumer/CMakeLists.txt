# A tiny program that uses an INSTALLED kdem through its CMake package, the way a user would.
# Built by the "install" ctest (tests/install_consumer/run.cmake), not by the kdem build itself.
cmake_minimum_required(VERSION 3.16)
project(kdem_install_consumer LANGUAGES CXX)

find_package(kdem 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE kdem::kdem)
