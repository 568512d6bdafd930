"""The `dut` of the `hil` service: pytest-embedded's `Dut` (pexpect on the console's output)
whose `write` types on the app's console, and whose `expect`/`expect_exact` fail soon after the
app has ended (a crash, an exit) with how it ended, instead of waiting out their timeout."""

import time
import typing as t

import pexpect
from pytest_embedded.dut import Dut
from pytest_embedded.utils import to_list

from .serial import HilSerial

#: pexpect's own default timeout, which pytest-embedded keeps.
DEFAULT_TIMEOUT_S = 30.0

#: How long an `expect` goes on reading after the app ended: its last output has to pass
#: pytest-embedded's queue and log file before the buffer is complete.
DRAIN_S = 1.0

#: The slices an `expect` is cut into while it watches the app.
SLICE_S = 0.25


class HilAppEnded(pexpect.EOF):
    """The app ended while an `expect` waited: the message says how, and what the buffer held.
    A `pexpect.EOF`, as pytest-embedded's other services raise when their process is gone."""


class HilDut(Dut):
    """`dut.expect(r'…')`, `dut.expect_exact('…')`, `dut.write('…')` on the host-built app.

    Attributes:
        serial (HilSerial): the app's process, its console and its UARTs (`dut.serial.uart(1)`)
    """

    def __init__(self, serial: HilSerial, **kwargs) -> None:
        self.serial = serial
        super().__init__(**kwargs)

    def write(self, data: t.AnyStr) -> None:
        self.serial.write(data)

    def uart(self, number: int):
        """The far end of UART `number` (`--hil-uart N`): `send(b'…')`, `expect(b'…')`."""
        return self.serial.uart(number)

    def expect(self, pattern, **kwargs):
        return self._watching_the_app(super().expect, pattern, kwargs)

    def expect_exact(self, pattern, **kwargs):
        return self._watching_the_app(super().expect_exact, pattern, kwargs)

    def _watching_the_app(self, method, pattern, kwargs):
        patterns = to_list(pattern)
        if kwargs.get('expect_all') or any(p in (pexpect.EOF, pexpect.TIMEOUT) for p in patterns):
            # Several matches in one call, or a test that waits for the end itself: as is.
            return method(pattern, **kwargs)
        timeout = kwargs.pop('timeout', DEFAULT_TIMEOUT_S)
        deadline = time.monotonic() + (DEFAULT_TIMEOUT_S if timeout is None else timeout)
        while True:
            left = deadline - time.monotonic()
            try:
                return method(pattern, timeout=max(0.0, min(SLICE_S, left)), **kwargs)
            except pexpect.TIMEOUT as timed_out:
                if left <= SLICE_S:
                    raise
                ended_at = self.serial.ended_at
                if ended_at is not None and time.monotonic() - ended_at >= DRAIN_S:
                    raise HilAppEnded(
                        f'the app {self.serial.exit_description} before {pattern!r} was seen\n{timed_out}'
                    ) from None
