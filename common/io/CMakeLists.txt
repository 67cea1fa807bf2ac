# io (issue 5): serial ports in termios raw mode, pseudo-terminals, and the append-only journal
# (a checksum per record, batched fsync, torn-tail detection and cut). No DDS.
meshsense_library(io
  SOURCES crc32c.cc journal.cc journal_format.cc journal_recover.cc serial.cc
  PUBLIC_DEPS meshsense::util Threads::Threads)

meshsense_test(io_test
  SOURCES test/journal_test.cc test/serial_test.cc
  DEPS meshsense::io
  LABELS unit)
