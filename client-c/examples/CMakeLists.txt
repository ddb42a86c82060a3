# A consumer of the rangedik CMake package, two ways:
#   installed:      cmake -S client-c/examples -B build -DCMAKE_PREFIX_PATH=<install prefix>
#   from a checkout: cmake -S client-c/examples -B build -DRANGEDIK_SOURCE_DIR=<checkout>/client-c
cmake_minimum_required(VERSION 3.21)
project(rangedik_servo_loop LANGUAGES CXX)

set(RANGEDIK_SOURCE_DIR "" CACHE PATH "client-c/ of a rangedik checkout (empty: find_package)")
if(RANGEDIK_SOURCE_DIR)
  add_subdirectory("${RANGEDIK_SOURCE_DIR}" rangedik)
else()
  find_package(rangedik CONFIG REQUIRED)
endif()

add_executable(servo_loop servo_loop.cpp)
target_link_libraries(servo_loop PRIVATE rangedik::rangedik)
