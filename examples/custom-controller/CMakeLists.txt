# A controller plugin built against an installed hyservo:
#   cmake -S examples/custom-controller -B build/example -DCMAKE_PREFIX_PATH=<hyservo prefix>
#   cmake --build build/example
#   hyservo run examples/custom-controller/example.toml --plugin build/example/libexample_pd.so
cmake_minimum_required(VERSION 3.25)
project(hyservo_example_pd LANGUAGES CXX)
find_package(hyservo 0.6 REQUIRED)
add_library(example_pd MODULE example_pd.cpp)
target_link_libraries(example_pd PRIVATE hyservo::hyservo)
