# The app's socket on loopback through HIL_NET_MAP: this module overrides the hil_net_map fixture
# to map the lab's telemetry address onto a socket of the test's, which answers the datagram.
import socket

import pytest
from pytest_embedded import Dut


@pytest.fixture
def telemetry():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(('127.0.0.1', 0))
    sock.settimeout(10)
    yield sock
    sock.close()


@pytest.fixture
def hil_net_map(telemetry) -> str:
    return f'192.168.50.200:5005=127.0.0.1:{telemetry.getsockname()[1]}'


def test_a_datagram_to_the_lab_reaches_the_test_and_the_reply_the_app(dut: Dut, telemetry) -> None:
    dut.expect_exact('sent 11 bytes to 192.168.50.200:5005')
    data, app_address = telemetry.recvfrom(64)
    assert data == b'telemetry 1'
    assert app_address[0].startswith('127.')
    telemetry.sendto(b'ack 1', app_address)
    dut.expect_exact('udp_echo: reply: ack 1')
