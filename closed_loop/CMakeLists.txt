# dnfkit::closed_loop -- the closed-loop learners (the thesis' rules on dnf's
# network, the controller with its filter banks) and their experiments: a
# trial of the line follower (datasets' line world).
dnfkit_library(closed_loop
  SOURCES src/controller.cpp src/learning_rules.cpp src/robot_trial.cpp
  PUBLIC dnfkit::datasets dnfkit::dnf)
