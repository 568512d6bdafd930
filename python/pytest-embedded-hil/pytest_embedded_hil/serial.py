"""The running app of the `hil` service: the host executable started with its console (UART 0:
stdin, stdout, stderr) on a pty whose output goes to pytest-embedded's message queue, each
UART asked for on a pty of its own (`HIL_UART_<n>`), `HIL_NET_MAP` for its sockets; killed and
reaped at teardown, whatever the test's outcome."""

import logging
import os
import pty
import signal
import subprocess
import threading
import tty

import pexpect.fdpexpect
from pytest_embedded.utils import to_bytes

from .app import HilApp

#: How the console's last line begins when the app ended by itself: `[hil] the app killed by
#: signal 11 (SIGSEGV)`, `[hil] the app exited with status 1`.
ENDED_MARK = b'[hil] the app '

#: How long the app has to end after SIGTERM (it stops at once: exit 0) before SIGKILL.
TERM_GRACE_S = 3.0


def describe_exit(returncode: int) -> str:
    """`exited with status 1`, `killed by signal 11 (SIGSEGV)`: what `Popen.returncode` means."""
    if returncode < 0:
        try:
            name = signal.Signals(-returncode).name
        except ValueError:
            name = 'unknown'
        return f'killed by signal {-returncode} ({name})'
    return f'exited with status {returncode}'


def _raw_pty() -> tuple[int, int]:
    """A pty pair whose slave is raw, as a UART is: no echo, no line editing, bytes as written."""
    master, slave = pty.openpty()
    tty.setraw(slave)
    return master, slave


class HilSerial:
    """The app as a process: `HilSerial(app, msg_queue, uarts=[1], net_map='…')`.

    Attributes:
        proc (subprocess.Popen): the app's process (leader of its own process group)
        uarts (dict[int, pexpect.fdpexpect.fdspawn]): the far end of each UART asked for:
            `send(b'…')` is what the app's `uart_read_bytes` gets, `expect(…)` reads what it wrote
        exit_description (str | None): how the app ended by itself (`killed by signal 11 (SIGSEGV)`),
            None while it runs or when the teardown ended it
    """

    def __init__(
        self,
        app: HilApp,
        msg_queue,
        uarts: list[int] | None = None,
        net_map: str | None = None,
    ) -> None:
        self.app = app
        self._q = msg_queue
        self._closing = False
        self.exit_description: str | None = None
        self.uarts: dict[int, pexpect.fdpexpect.fdspawn] = {}
        self._uart_slaves: list[int] = []

        env = dict(os.environ)
        if net_map:
            env['HIL_NET_MAP'] = net_map
        for number in uarts or []:
            master, slave = _raw_pty()
            # The slave stays open here too, so the far end reads no EIO before the app opens it.
            self._uart_slaves.append(slave)
            self.uarts[number] = pexpect.fdpexpect.fdspawn(master, timeout=10)
            env[f'HIL_UART_{number}'] = os.ttyname(slave)

        self._console, console_slave = _raw_pty()
        logging.info('hil: starting %s', app.executable)
        try:
            self.proc = subprocess.Popen(
                [app.executable],
                stdin=console_slave,
                stdout=console_slave,
                stderr=console_slave,
                env=env,
                start_new_session=True,
            )
        except OSError:
            self._close_fds()
            raise
        finally:
            os.close(console_slave)
        self._reader = threading.Thread(target=self._forward_console, name='hil-console', daemon=True)
        self._reader.start()

    @property
    def pid(self) -> int:
        return self.proc.pid

    def _forward_console(self) -> None:
        """Console bytes to the message queue until the app's end closes the pty (EIO)."""
        while True:
            try:
                data = os.read(self._console, 4096)
            except OSError:
                break
            if not data:
                break
            self._q.put(data)
        returncode = self.proc.wait()
        if not self._closing:
            self.exit_description = describe_exit(returncode)
            self._q.put(b'\n' + ENDED_MARK + self.exit_description.encode() + b'\n')

    def write(self, data) -> None:
        """Types `data` on the console (a str gets a trailing newline, as pytest-embedded's
        serial services do)."""
        os.write(self._console, to_bytes(data, '\n'))

    def uart(self, number: int) -> pexpect.fdpexpect.fdspawn:
        """The far end of UART `number` (given with `--hil-uart`)."""
        if number not in self.uarts:
            raise KeyError(f'UART {number} has no pty: give --hil-uart {number} (given: {sorted(self.uarts)})')
        return self.uarts[number]

    def _signal_group(self, signum: int) -> None:
        try:
            os.killpg(self.proc.pid, signum)
        except ProcessLookupError:
            pass

    def close(self) -> None:
        """Ends the app's process group (SIGTERM, then SIGKILL after `TERM_GRACE_S`) and reaps it."""
        self._closing = self.proc.poll() is None
        self._signal_group(signal.SIGTERM)
        try:
            self.proc.wait(timeout=TERM_GRACE_S)
        except subprocess.TimeoutExpired:
            self._signal_group(signal.SIGKILL)
            self.proc.wait()
        self._signal_group(signal.SIGKILL)
        self._reader.join(timeout=TERM_GRACE_S)
        self._close_fds()

    def _close_fds(self) -> None:
        for end in self.uarts.values():
            end.close()
        for slave in self._uart_slaves:
            os.close(slave)
        self.uarts.clear()
        self._uart_slaves.clear()
        if getattr(self, '_console', None) is not None:
            os.close(self._console)
            self._console = None
