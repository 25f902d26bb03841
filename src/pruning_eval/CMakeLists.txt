cmake_minimum_required(VERSION 3.16)
project(pruning_eval)

find_package(catkin REQUIRED)
catkin_package()
