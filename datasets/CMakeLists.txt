# dnfkit::datasets -- simulators and loaders for public data sets.
# The Glasgow loader reads its text tables through io (no cycle: io never
# uses datasets). The line-follower trials, which run dnf's learners in the
# line world, are closed_loop's.
dnfkit_library(datasets
  SOURCES src/eeg_emg.cpp src/families.cpp src/glasgow.cpp src/line_world.cpp src/semi_synthetic.cpp src/simulator.cpp
  PUBLIC dnfkit::dsp
  PRIVATE dnfkit::io)
