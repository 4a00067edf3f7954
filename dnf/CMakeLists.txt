# dnfkit::dnf -- networks, learning rules, the Deep Neuronal Filter.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
dnfkit_library(dnf
  SOURCES src/activation.cpp src/backprop.cpp src/closed_loop_controller.cpp src/deep_neuronal_filter.cpp src/learning_rules.cpp src/network.cpp
          src/noise_canceller.cpp src/text_format.cpp
  PUBLIC dnfkit::dsp Eigen3::Eigen)
# Lets tests forbid Eigen heap allocation on the per-sample path (a flag
# check on Eigen's malloc; defined for every user so all units agree).
target_compile_definitions(dnfkit_dnf PUBLIC EIGEN_RUNTIME_NO_MALLOC)
