# Espressif-style tests of the hello app: the greeting, the real clock, a console round trip.
import time

import pytest
from pytest_embedded import Dut


def test_hello_world(dut: Dut) -> None:
    dut.expect_exact('Hello world!')
    dut.expect(r'I \(\d+\) hello: uptime 1 s')


def test_uptime_lines_come_a_second_apart_on_the_real_clock(dut: Dut) -> None:
    dut.expect_exact('uptime 1 s')
    first = time.monotonic()
    dut.expect_exact('uptime 2 s')
    gap = time.monotonic() - first
    assert 0.8 < gap < 1.5, f'uptime lines {gap:.3f} s apart'


def test_console_round_trip(dut: Dut) -> None:
    dut.expect_exact('Hello world!')
    dut.write('robotat rig')
    found = dut.expect(r'got (\d+) bytes, reversed: ([^\r\n]+)')
    assert found.group(1) == b'11'
    assert found.group(2) == b'gir tatobor'


def test_the_apps_sdkconfig_is_the_one_it_was_built_with(dut: Dut) -> None:
    # as pytest-embedded-idf's `dut.app.sdkconfig`: names without CONFIG_, typed values
    config = dut.app.sdkconfig
    assert config['IDF_TARGET'] == 'esp32'
    assert config['FREERTOS_HZ'] == 100
    assert config['ESP_TASK_WDT_INIT'] is True
    assert config['ESPTOOLPY_FLASHSIZE_16MB'] is False
    assert config['ESP_TASK_WDT_TIMEOUT_S'] == 5
    assert dut.app.config == 'default'
    dut.expect_exact('Hello world!')
    assert dut.target == 'esp32'


@pytest.mark.parametrize('config', ['wdt7'], indirect=True)
def test_a_ci_configuration_builds_from_its_sdkconfig_ci_file(dut: Dut) -> None:
    # ESP-IDF's `config` fixture: the app built with sdkconfig.ci.wdt7
    assert dut.app.config == 'wdt7'
    assert dut.app.sdkconfig['ESP_TASK_WDT_TIMEOUT_S'] == 7
    assert dut.app.sdkconfig['ESP_TASK_WDT_PANIC'] is True
    dut.expect_exact('Hello world!')
