"""The pytest plugin (entry point `pytest11`): registers the `hil` service with pytest-embedded,
its options, the fixtures that let a test parametrize them, the `rig` fixture, and, when the
service is on, the DUT's classes (HilApp, HilSerial, HilDut) in place of pytest-embedded's.

pytest-embedded knows its services by a fixed table (`SERVICE_LIB_NAMES`) and picks the classes
of `app`, `serial` and `dut` in one function of its own; this plugin adds `hil` to the table and
replaces those three classes in the choice that function made (the `_fixture_classes_and_options`
fixture), so every other fixture of pytest-embedded (the pexpect log, the message queue, the
junit report, `--count`) works as for its own services.
"""

import logging
from dataclasses import dataclass

import pytest
from pytest_embedded import utils as embedded_utils

from .app import DEFAULT_CONFIG, HOST_TARGET, HilApp, find_hil_runner
from .dut import HilDut
from .rig import Rig
from .serial import HilSerial

SERVICE = 'hil'

# What `--embedded-services hil` imports to check the service is installed: this package.
embedded_utils.SERVICE_LIB_NAMES.setdefault(SERVICE, 'pytest-embedded-hil')

#: Services the `hil` service can be combined with: it is the app, serial and dut itself.
COMBINABLE = {'base', 'idf', SERVICE}


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup('embedded-hil', 'pytest-embedded-hil (the hil service: ESP-IDF apps built for the host)')
    group.addoption(
        '--hil-runner',
        help='the hil-runner binary (default: $HIL_RUNNER, else hil-runner on PATH)',
    )
    group.addoption(
        '--hil-set-config',
        action='append',
        default=[],
        metavar='CONFIG_X=VALUE',
        help='a configuration value for the build, as hil-runner idf build --set-config (repeatable)',
    )
    group.addoption(
        '--hil-uart',
        action='append',
        type=int,
        default=[],
        metavar='N',
        help='give UART N a pty of its own (HIL_UART_N); the test reaches it as dut.uart(N) (repeatable)',
    )
    group.addoption(
        '--hil-net-map',
        metavar='LABIP:PORT=HOSTIP:PORT,…',
        help="the app's HIL_NET_MAP (default: the environment's)",
    )


def _param_or_option(request: pytest.FixtureRequest, name: str):
    return getattr(request, 'param', None) or request.config.getoption(name)


@pytest.fixture
def hil_set_config(request: pytest.FixtureRequest) -> list[str]:
    """The build's `CONFIG_X=VALUE` settings: `--hil-set-config`, or this fixture parametrized
    (`@pytest.mark.parametrize('hil_set_config', [['CONFIG_X=1']], indirect=True)`)."""
    return list(_param_or_option(request, 'hil_set_config'))


@pytest.fixture
def hil_uarts(request: pytest.FixtureRequest) -> list[int]:
    """The UARTs given a pty: `--hil-uart N`, or this fixture parametrized."""
    return [int(n) for n in _param_or_option(request, 'hil_uart')]


@pytest.fixture
def hil_net_map(request: pytest.FixtureRequest) -> str | None:
    """The app's `HIL_NET_MAP`: `--hil-net-map`, or this fixture parametrized."""
    return _param_or_option(request, 'hil_net_map')


@pytest.fixture
def config(request: pytest.FixtureRequest) -> str:
    """ESP-IDF's own conftest fixture: the CI configuration the app is built with, `default`
    unless parametrized (`@pytest.mark.parametrize('config', ['rtc'], indirect=True)`); the
    build takes the app's `sdkconfig.ci.NAME` (`sdkconfig.ci` for `default`), as ESP-IDF's CI
    builds its examples."""
    return getattr(request, 'param', None) or DEFAULT_CONFIG


@dataclass
class HilSettings:
    """What the build and the run take from the options (or the parametrized fixtures)."""

    hil_runner: str | None
    set_config: list[str]
    uarts: list[int]
    net_map: str | None
    ci_config: str


@pytest.fixture(autouse=True)
def _hil_settings(request, hil_set_config, hil_uarts, hil_net_map, config) -> HilSettings:
    # Autouse, so the fixtures above are in every test's closure and can be parametrized.
    return HilSettings(request.config.getoption('hil_runner'), hil_set_config, hil_uarts, hil_net_map, config)


@pytest.fixture
def rig(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Rig:
    """`rig.run("fixtures/scenarios/idf-route1.toml", firmware="idf:DIR")`: a scenario run into
    a fresh directory, its parsed summary.json and the directory (`RigRun`)."""
    return Rig(find_hil_runner(request.config.getoption('hil_runner')), lambda: tmp_path_factory.mktemp('rig-run'))


@pytest.fixture
def log_minimum_free_heap_size(dut):
    """ESP-IDF's own conftest fixture, for its examples' pytest files: reads the
    `Minimum free heap size: N bytes` line the app prints and logs N."""

    def log() -> None:
        found = dut.expect(r'Minimum free heap size: (\d+) bytes')
        logging.info('minimum free heap size: %s bytes', found.group(1).decode())

    return log


def _each_dut(value):
    """pytest-embedded's multi-DUT fixtures give a tuple (one per DUT) when `--count` > 1."""
    return list(value) if isinstance(value, tuple) else [value]


def _refuse_services_it_replaces(services: list[str]) -> None:
    others = sorted(set(services) - COMBINABLE)
    if others:
        raise pytest.UsageError(
            f'the hil service runs the app itself: it cannot be combined with {", ".join(others)} '
            f'(use --embedded-services hil or idf,hil)'
        )


def _option_services(config: pytest.Config) -> list[str]:
    return [s.strip() for s in (config.getoption('embedded_services') or '').split(',') if s.strip()]


def pytest_configure(config: pytest.Config) -> None:
    services = _option_services(config)
    if SERVICE in services:
        _refuse_services_it_replaces(services)
        _know_the_host_target()


def _know_the_host_target() -> None:
    """`idf_parametrize('target', ['supported_targets'])` expands to the chips of the ESP-IDF
    checkout in `$IDF_PATH` (esp-bool-parser reads them there); without one the list is empty and
    the test has no case at all. The host build is an esp32: that is then the list."""
    try:
        from pytest_embedded_idf.utils import supported_targets
    except ImportError:
        return
    if not supported_targets.get():
        supported_targets.set([HOST_TARGET])


def _use_hil_classes(options, services: list[str], settings: HilSettings, target) -> None:
    _refuse_services_it_replaces(services)
    app_kwargs = options.kwargs['app']
    options.classes['app'] = HilApp
    options.kwargs['app'] = {
        'app_path': app_kwargs.get('app_path'),
        'build_dir': app_kwargs.get('build_dir'),
        'hil_runner': settings.hil_runner,
        'set_config': settings.set_config,
        'ci_config': settings.ci_config,
        'target': target,
    }
    options.classes['serial'] = HilSerial
    options.kwargs['serial'] = {
        'app': None,  # pytest-embedded puts the app here
        'msg_queue': options.kwargs['dut']['msg_queue'],
        'uarts': settings.uarts,
        'net_map': settings.net_map,
    }
    options.classes['dut'] = HilDut
    options.kwargs['dut']['serial'] = None  # pytest-embedded puts the serial here


@pytest.hookimpl(wrapper=True)
def pytest_fixture_setup(fixturedef, request):
    result = yield
    if fixturedef.argname == '_fixture_classes_and_options':
        services = request.getfixturevalue('_services')
        targets = request.getfixturevalue('target')
        settings = request.getfixturevalue('_hil_settings')
        options_per_dut = _each_dut(result)
        services_per_dut = services if isinstance(services, tuple) else [services] * len(options_per_dut)
        targets_per_dut = targets if isinstance(targets, tuple) else [targets] * len(options_per_dut)
        for options, dut_services, target in zip(options_per_dut, services_per_dut, targets_per_dut, strict=True):
            if SERVICE in dut_services:
                _use_hil_classes(options, dut_services, settings, target)
    return result


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """With the hil service and `--target T`, tests parametrized for another target are
    deselected, as ESP-IDF's own conftest does (`idf_parametrize('target', ['supported_targets'])`
    makes one test per chip)."""
    services = _option_services(config)
    target = config.getoption('target', None)
    if SERVICE not in services or not target:
        return
    kept, deselected = [], []
    for item in items:
        params = getattr(item, 'callspec', None)
        item_target = params.params.get('target', target) if params else target
        (kept if item_target == target else deselected).append(item)
    if deselected:
        config.hook.pytest_deselected(items=deselected)
        items[:] = kept
