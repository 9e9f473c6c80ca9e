# A consumer of the installed package: find_package(hyservo) and one closed loop.
cmake_minimum_required(VERSION 3.25)
project(hyservo_consumer LANGUAGES CXX)
find_package(hyservo REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE hyservo::hyservo)
