cmake_minimum_required(VERSION 3.16)
project(pruning_msgs)

find_package(catkin REQUIRED COMPONENTS geometry_msgs message_generation std_msgs)

add_message_files(FILES
  Contact.msg
  Contacts.msg
  GroundTruth.msg
  PruningPoint.msg
  PruningPoints.msg
  ServoState.msg
  SimStatus.msg
  TrackedPoint.msg
  TrackedPoints.msg
  TrackerQuery.msg
  TrialResult.msg
)
add_service_files(FILES
  AbortServo.srv
  AddTrackerQuery.srv
  CutBranch.srv
  ListPruningPoints.srv
  PlaceOccluder.srv
  ResetSim.srv
  StartServo.srv
)
generate_messages(DEPENDENCIES geometry_msgs std_msgs)

catkin_package(CATKIN_DEPENDS geometry_msgs message_runtime std_msgs)
