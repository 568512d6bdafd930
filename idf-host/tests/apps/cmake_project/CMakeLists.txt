# An ESP-IDF project as idf.py builds it: EXTRA_COMPONENT_DIRS and a build property set before
# project(), read back by main.
cmake_minimum_required(VERSION 3.16)
set(EXTRA_COMPONENT_DIRS shared)
include($ENV{IDF_PATH}/tools/cmake/project.cmake)
idf_build_set_property(COMPILE_OPTIONS "-DFROM_BUILD_PROPERTY=7" APPEND)
project(cmake_project)
