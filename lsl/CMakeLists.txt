# dnfkit::lsl -- Lab Streaming Layer: an implementation of the protocol (the
# outlet, the inlet as an io source, the resolver, liblsl's configuration
# files); liblsl itself is only a test partner (tests/lsl/). The stream
# description it sends is io's (io/stream_info.hpp), which the XDF reader
# shares. The wire-level parsers (protocol, query) are private: their
# headers are in private/, which only tests and fuzzers reach, through
# dnfkit::lsl_private. Asio is PRIVATE: no public header includes it.
dnfkit_library(lsl
  SOURCES src/config.cpp src/inlet_source.cpp src/outlet.cpp src/protocol.cpp src/query.cpp src/resolver.cpp
  PUBLIC dnfkit::io
  PRIVATE Boost::headers Threads::Threads)
target_include_directories(dnfkit_lsl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/private)
# The private parsers for the tests and fuzzers (never installed or exported).
add_library(dnfkit_lsl_private INTERFACE)
add_library(dnfkit::lsl_private ALIAS dnfkit_lsl_private)
target_include_directories(dnfkit_lsl_private INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/private)
target_link_libraries(dnfkit_lsl_private INTERFACE dnfkit::lsl)
