# UART 1 on a pty of its own (the hil_uarts fixture, as --hil-uart 1 would): what the test sends
# comes back upper-cased, and the console logs each burst.
import pytest
from pytest_embedded import Dut


@pytest.mark.parametrize('hil_uarts', [[1]], indirect=True)
def test_uart_echo(dut: Dut) -> None:
    dut.expect_exact('echoing UART 1')
    uart = dut.uart(1)
    uart.send(b'robotat\n')
    uart.expect_exact(b'ROBOTAT\n', timeout=10)
    dut.expect_exact('uart_echo: echoed 8 bytes')


def test_a_uart_without_a_pty_is_named(dut: Dut) -> None:
    with pytest.raises(KeyError, match='give --hil-uart 1'):
        dut.uart(1)
