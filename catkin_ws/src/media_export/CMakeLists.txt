cmake_minimum_required(VERSION 3.0.2)
project(media_export)
# Nothing to build: see package.xml.
find_package(catkin REQUIRED)
catkin_package()
