# A program outside the gvio tree, built against an installed gvio:
#   cmake -S examples/run_pipeline -B B -DCMAKE_PREFIX_PATH=<gvio install prefix>
cmake_minimum_required(VERSION 3.16)
project(run_pipeline LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(gvio REQUIRED)
add_executable(run_pipeline main.cpp)
target_link_libraries(run_pipeline PRIVATE gvio::pipeline)
