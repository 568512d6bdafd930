"""The `dut` of the `hil` service: pytest-embedded's `Dut` (pexpect on the console's output)
whose `write` types on the app's console, and whose `expect`/`expect_exact` fail as soon as the
app's end has come through (a crash, an exit) with how it ended, instead of waiting out their
timeout."""

import os
import time
import typing as t

import pexpect
from pytest_embedded.dut import Dut
from pytest_embedded.utils import to_list

from .serial import ENDED_MARK, HilSerial

#: pexpect's own default timeout, which pytest-embedded keeps.
DEFAULT_TIMEOUT_S = 30.0

#: The slices an `expect` is cut into while it watches the app.
SLICE_S = 0.25

#: How much of the log's end is searched for the end mark (the mark is the last line written).
END_MARK_TAIL = 256


class HilAppEnded(pexpect.EOF):
    """The app ended while an `expect` waited: the message says how, and what the buffer held.
    A `pexpect.EOF`, as pytest-embedded's other services raise when their process is gone."""


class HilDut(Dut):
    """`dut.expect(r'…')`, `dut.expect_exact('…')`, `dut.write('…')` on the host-built app.

    Attributes:
        serial (HilSerial): the app's process, its console and its UARTs (`dut.serial.uart(1)`)
        target (str): the app's target, `esp32` (pytest-embedded-idf's `IdfDut.target`)
    """

    def __init__(self, serial: HilSerial, **kwargs) -> None:
        self.serial = serial
        super().__init__(**kwargs)

    @property
    def target(self) -> str:
        return self.app.target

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
        end_logged = False
        while True:
            left = deadline - time.monotonic()
            try:
                return method(pattern, timeout=max(0.0, min(SLICE_S, left)), **kwargs)
            except pexpect.TIMEOUT as timed_out:
                if left <= SLICE_S:
                    raise
                if end_logged:
                    # A whole slice read the log to its end, the mark and all before it: no match.
                    raise HilAppEnded(
                        f'the app {self.serial.exit_description} before {pattern!r} was seen\n{timed_out}'
                    ) from None
                end_logged = self.serial.exit_description is not None and self._end_mark_logged()

    def _end_mark_logged(self) -> bool:
        """Whether the app's end mark, its last output, has reached the log file pexpect reads
        (through pytest-embedded's queue and listener, however late)."""
        with open(self.logfile, 'rb') as log:
            size = log.seek(0, os.SEEK_END)
            log.seek(max(0, size - END_MARK_TAIL))
            return ENDED_MARK in log.read()
