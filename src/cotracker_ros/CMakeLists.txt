cmake_minimum_required(VERSION 3.16)
project(cotracker_ros)

find_package(catkin REQUIRED)
catkin_package()
