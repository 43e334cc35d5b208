# A project outside poresift's build that uses the installed package, as a user's would:
#   cmake -S tests/consumer -B BUILD -DCMAKE_PREFIX_PATH=PREFIX && cmake --build BUILD && BUILD/consumer BED
# The suite builds and runs it against a fresh install of the build tree (tests/consumer/run.cmake,
# the ctest package.consumer).
cmake_minimum_required(VERSION 3.25)
project(poresift_consumer LANGUAGES CXX)

find_package(poresift 0.1 REQUIRED)
message(STATUS "poresift ${poresift_VERSION} from ${poresift_DIR}")

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE poresift::poresift poresift::io)
