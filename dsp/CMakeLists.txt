# dnfkit::dsp -- streaming filters, adaptive filters, spectra, averaging.
dnfkit_library(dsp
  SOURCES src/band.cpp src/biquad.cpp src/butterworth.cpp src/epochs.cpp src/evoked.cpp src/filter_bank.cpp src/fir.cpp src/lms.cpp src/quality.cpp
          src/stamp_clock.cpp src/stats.cpp src/welch.cpp src/window.cpp src/zero_phase.cpp src/beat_snr.cpp
  PRIVATE PkgConfig::FFTW3 Boost::headers)
