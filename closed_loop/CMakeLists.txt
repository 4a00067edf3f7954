# dnfkit::closed_loop -- the closed-loop experiments: a trial of the line
# follower (datasets' line world) steered by a learning controller (dnf's).
dnfkit_library(closed_loop
  SOURCES src/robot_trial.cpp
  PUBLIC dnfkit::datasets dnfkit::dnf)
