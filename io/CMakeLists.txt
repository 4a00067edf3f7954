# dnfkit::io -- sources and sinks: files (text tables, audio, EDF).
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
dnfkit_library(io
  SOURCES src/atomic_file.cpp src/attys_emulator.cpp src/attys_protocol.cpp src/attys_source.cpp src/live_recorder.cpp src/recording.cpp src/replay_source.cpp
          src/table.cpp
  PUBLIC dnfkit::dsp dnfkit::dnf
  PRIVATE PkgConfig::SNDFILE edf bluetooth Boost::headers Threads::Threads)
