"""The app of the `hil` service: an ESP-IDF app directory built for the host by
`hil-runner idf build DIR` (which prints the executable's path), and where `hil-runner` is."""

import os
import shutil
import subprocess

from pytest_embedded.app import App

#: The only target the host layer builds for (idf-host is an ESP32).
HOST_TARGET = 'esp32'

#: ESP-IDF's CI configuration when a test names none (its conftest's `DEFAULT_SDKCONFIG`).
DEFAULT_CONFIG = 'default'

#: The environment variable naming the hil-runner binary (the `--hil-runner` option wins).
HIL_RUNNER_ENV = 'HIL_RUNNER'


class HilBuildError(Exception):
    """`hil-runner idf build` failed: its message (CMake's or the compiler's, with file:line)."""


def find_hil_runner(option: str | None = None) -> str:
    """The hil-runner binary: `option` (`--hil-runner PATH`), else `$HIL_RUNNER`, else `hil-runner`
    on PATH; a clear error when none is there."""
    for candidate, source in ((option, '--hil-runner'), (os.environ.get(HIL_RUNNER_ENV), f'${HIL_RUNNER_ENV}')):
        if candidate:
            if not (os.path.isfile(candidate) and os.access(candidate, os.X_OK)):
                raise FileNotFoundError(f'{source} {candidate}: not an executable file')
            return candidate
    found = shutil.which('hil-runner')
    if found is None:
        raise FileNotFoundError(
            'hil-runner not found: give --hil-runner PATH or set HIL_RUNNER '
            '(cargo build -p hil-runner builds it into target/debug/hil-runner)'
        )
    return found


class HilApp(App):
    """An ESP-IDF app built for the host.

    Attributes:
        app_path (str): the app's directory (`--app-path`, default the test file's directory)
        executable (str): the built host executable (`hil-runner idf build`'s answer)
        elf_file (str): the same path, under the name ESP-IDF's apps use for the ELF
        target (str): always `esp32`
        set_config (list[str]): the `CONFIG_X=VALUE` given to the build: the CI configuration's
            (`sdkconfig.ci.NAME` of the `config` fixture), then `--hil-set-config`'s
        config (str): that CI configuration's name (`default`: `sdkconfig.ci`, if the app has one)
        build_log (str): what the build printed on stderr (warnings of a successful build)
        sdkconfig (dict): the configuration it was built with, as pytest-embedded-idf's
            `IdfApp.sdkconfig` gives it: names without `CONFIG_`, `y`/unset options True/False,
            numbers int, strings unquoted
    """

    def __init__(
        self,
        app_path: str | None = None,
        build_dir: str | None = None,
        hil_runner: str | None = None,
        set_config: list[str] | None = None,
        ci_config: str | None = None,
        target: str | None = None,
        **kwargs,
    ) -> None:
        super().__init__(app_path=app_path, build_dir=build_dir, **kwargs)
        if target not in (None, HOST_TARGET):
            raise ValueError(f'target {target!r}: the hil service builds for {HOST_TARGET} only (the host layer)')
        self.target = HOST_TARGET
        self.config = ci_config or DEFAULT_CONFIG
        self.set_config = ci_settings(self.app_path, self.config) + list(set_config or [])
        self.hil_runner = find_hil_runner(hil_runner)
        self.executable, self.build_log = self._build()
        self.elf_file = self.executable
        self.sdkconfig = read_sdkconfig(os.path.join(os.path.dirname(self.executable), 'sdkconfig'))

    def _build(self) -> tuple[str, str]:
        command = [self.hil_runner, 'idf', 'build', self.app_path]
        for setting in self.set_config:
            command += ['--set-config', setting]
        done = subprocess.run(command, capture_output=True, text=True, stdin=subprocess.DEVNULL, check=False)
        if done.returncode != 0:
            raise HilBuildError(
                f'building {self.app_path} for the host failed ({" ".join(command)}, exit {done.returncode}):\n'
                f'{done.stderr.rstrip()}'
            )
        lines = done.stdout.strip().splitlines()
        if not lines or not os.path.isfile(lines[-1]):
            raise HilBuildError(f'{" ".join(command)} printed no executable: {done.stdout!r}')
        return lines[-1], done.stderr


def ci_settings(app_path: str, name: str) -> list[str]:
    """The `CONFIG_X=VALUE` lines of the app's CI configuration `name` (`sdkconfig.ci.NAME`,
    `sdkconfig.ci` for `default`; `# CONFIG_X is not set` as `CONFIG_X=n`): none for a
    `default` the app does not have, an error for another missing one."""
    file = os.path.join(app_path, 'sdkconfig.ci' if name == DEFAULT_CONFIG else f'sdkconfig.ci.{name}')
    if not os.path.isfile(file):
        if name == DEFAULT_CONFIG:
            return []
        raise HilBuildError(f'the test asks for the CI configuration {name!r}, but {file} does not exist')
    settings = []
    with open(file, encoding='utf-8') as f:
        for line in f.read().splitlines():
            line = line.strip()
            if line.startswith('# CONFIG_') and line.endswith(' is not set'):
                settings.append(line[2 : -len(' is not set')] + '=n')
            elif line.startswith('CONFIG_') and '=' in line:
                settings.append(line)
    return settings


def read_sdkconfig(path: str) -> dict:
    """An `sdkconfig` file as a dict (`CONFIG_X=y` → `{'X': True}`, `# CONFIG_X is not set` →
    `False`, `0x10`/`16` → 16, `"text"` → `'text'`); a build without one gives {}."""
    values: dict = {}
    try:
        with open(path, encoding='utf-8') as f:
            lines = f.read().splitlines()
    except FileNotFoundError:
        return values
    for line in lines:
        line = line.strip()
        if line.startswith('# CONFIG_') and line.endswith(' is not set'):
            values[line[len('# CONFIG_') : -len(' is not set')]] = False
            continue
        if not line.startswith('CONFIG_') or '=' not in line:
            continue
        name, value = line[len('CONFIG_') :].split('=', 1)
        if value == 'y':
            values[name] = True
        elif len(value) >= 2 and value[0] == value[-1] == '"':
            values[name] = value[1:-1].replace('\\"', '"').replace('\\\\', '\\')
        else:
            try:
                values[name] = int(value, 0)
            except ValueError:
                values[name] = value
    return values
