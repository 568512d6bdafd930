# An app that crashes: the panic line on the console, and an expect that cannot be met any more
# fails as soon as the app's end has come through (not at its timeout) saying how the app ended.
import time

import pytest
from pytest_embedded import Dut
from pytest_embedded_hil import HilAppEnded


def test_a_crash_is_reported(dut: Dut) -> None:
    dut.expect_exact('about to crash')
    dut.expect(r'Guru Meditation Error: host signal 11 \(SEGV\) in task "crasher"')
    start = time.monotonic()
    with pytest.raises(HilAppEnded, match=r'killed by signal 11 \(SIGSEGV\)'):
        dut.expect_exact('never printed', timeout=30)
    assert time.monotonic() - start < 10
    assert dut.serial.exit_description == 'killed by signal 11 (SIGSEGV)'
