# dnfkit::io -- sources and sinks: files (text tables, audio, EDF/BDF), the
# Attys amplifier and its emulator, the live BDF+ recorder, Lab Streaming
# Layer (an implementation of the protocol; liblsl is only a test partner).
# It uses neither dsp nor dnf, and no public header includes a dependency:
# all are PRIVATE.
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
dnfkit_library(io
  SOURCES src/atomic_file.cpp src/attys_emulator.cpp src/attys_protocol.cpp src/attys_source.cpp src/live_recorder.cpp
          src/brainvision.cpp src/xdf.cpp src/lsl_config.cpp src/lsl_inlet_source.cpp src/lsl_outlet.cpp src/lsl_protocol.cpp src/lsl_query.cpp
          src/lsl_resolver.cpp src/lsl_xml.cpp src/recording.cpp src/recording_session.cpp src/replay_source.cpp
          src/table.cpp
  PRIVATE PkgConfig::SNDFILE edf bluetooth Boost::headers Threads::Threads)
