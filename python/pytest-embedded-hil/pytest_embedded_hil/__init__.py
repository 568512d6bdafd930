"""pytest-embedded's `hil` service: an ESP-IDF app built for the host by `hil-runner idf build`
and run as the DUT, its console on a pty, its UARTs on ptys of their own (`HIL_UART_<n>`), its
sockets on loopback (`HIL_NET_MAP`), on the real clock.

`HilApp` builds the app, `HilSerial` runs it (and kills and reaps it at teardown), `HilDut` is
the `dut` fixture: pytest-embedded's own `Dut` (pexpect on the console's output), writing to the
console, and failing an `expect` soon after the app has ended instead of at its timeout.
"""

from .app import HilApp, HilBuildError, find_hil_runner
from .dut import HilAppEnded, HilDut
from .serial import HilSerial

__all__ = [
    'HilApp',
    'HilAppEnded',
    'HilBuildError',
    'HilDut',
    'HilSerial',
    'find_hil_runner',
]
