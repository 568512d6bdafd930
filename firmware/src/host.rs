//! Host adapters: the firmware's links on std sockets and a serial port.
