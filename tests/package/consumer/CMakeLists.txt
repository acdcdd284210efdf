# A project outside semform that uses the installed package (tests/package/run_consumer.cmake).
cmake_minimum_required(VERSION 3.20)
project(semform_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(semform 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE semform::validity)
