# A program using toho as a library, either way a project can take it:
#   installed:       cmake -S . -B build -DCMAKE_PREFIX_PATH=<toho's install prefix>
#   source tree:     cmake -S . -B build -DTOHO_SOURCE_DIR=<a toho-vk checkout>
# Nothing else is set: toho's target carries C++20, its include path and its link needs.
cmake_minimum_required(VERSION 3.25)
project(hello_generate LANGUAGES CXX)

set(TOHO_SOURCE_DIR "" CACHE PATH "A toho-vk source tree to build with add_subdirectory (else find_package)")
if(TOHO_SOURCE_DIR)
  add_subdirectory(${TOHO_SOURCE_DIR} toho EXCLUDE_FROM_ALL)
else()
  find_package(toho CONFIG REQUIRED)
endif()

add_executable(hello_generate main.cpp)
target_link_libraries(hello_generate PRIVATE toho::toho)
