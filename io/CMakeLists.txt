# dnfkit::io -- sources and sinks: files (text tables, audio, EDF/BDF,
# BrainVision, XDF), the Attys amplifier and its emulator, the live BDF+
# recorder, and the stream description (XML, LSL's <info>) that XDF files
# and the network library (lsl/) share.
# It uses neither dsp nor dnf, and no public header includes a dependency:
# all are PRIVATE.
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
dnfkit_library(io
  SOURCES src/atomic_file.cpp src/attys_emulator.cpp src/attys_protocol.cpp src/attys_source.cpp src/live_recorder.cpp
          src/brainvision.cpp src/xdf.cpp src/stream_info.cpp src/xml.cpp src/recording.cpp src/recording_session.cpp src/replay_source.cpp
          src/table.cpp
  PRIVATE PkgConfig::SNDFILE edf bluetooth Boost::headers Threads::Threads)
