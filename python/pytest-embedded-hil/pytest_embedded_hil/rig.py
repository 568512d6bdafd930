"""The `rig` fixture's object: `rig.run(scenario, firmware=…)` runs `hil-runner run` into a fresh
directory and returns the parsed summary.json with the directory."""

import json
import subprocess
from dataclasses import dataclass
from pathlib import Path


class RigError(Exception):
    """`hil-runner run` did not run the scenario (a usage or config error, exit 2): its message."""


@dataclass
class RigRun:
    """One scenario run.

    Attributes:
        summary (dict): summary.json as parsed (`verdict`, `cause`, `cross_track_error_m`, …)
        out_dir (Path): the run's `--out` directory (trace.jsonl, summary.json, firmware.log, …)
        exit_code (int): hil-runner's exit code: 0 passed, 1 an assertion failed, 3 the firmware
            crashed or hung
        stdout (str): what hil-runner printed
        stderr (str): its log lines
    """

    summary: dict
    out_dir: Path
    exit_code: int
    stdout: str
    stderr: str

    @property
    def verdict(self) -> str:
        return self.summary['verdict']


class Rig:
    """Runs scenarios with `hil-runner` (found as the `hil` service finds it)."""

    def __init__(self, hil_runner: str, make_dir) -> None:
        self.hil_runner = hil_runner
        self._make_dir = make_dir

    def run(
        self,
        scenario: str | Path,
        firmware: str | None = None,
        clock: str | None = None,
        seed: int | None = None,
        settings: dict[str, object] | None = None,
    ) -> RigRun:
        """`hil-runner run SCENARIO [--firmware F] [--clock C] [--seed N] [--set K=V]… --out DIR`.

        `firmware` is hil-runner's (`reference`, `idf:DIR`, `exec:CMD`); relative paths are the
        current directory's, as on hil-runner's command line. Exit 0, 1 and 3 give the run
        (summary.json is written for each); anything else raises `RigError` with hil-runner's
        message."""
        out_dir = Path(self._make_dir())
        command = [self.hil_runner, 'run', str(scenario), '--out', str(out_dir)]
        if firmware is not None:
            command += ['--firmware', firmware]
        if clock is not None:
            command += ['--clock', clock]
        if seed is not None:
            command += ['--seed', str(seed)]
        for key, value in (settings or {}).items():
            command += ['--set', f'{key}={value}']
        done = subprocess.run(command, capture_output=True, text=True, stdin=subprocess.DEVNULL, check=False)
        summary_path = out_dir / 'summary.json'
        if done.returncode not in (0, 1, 3) or not summary_path.is_file():
            raise RigError(f'{" ".join(command)} exited {done.returncode}:\n{done.stderr.rstrip()}')
        return RigRun(
            summary=json.loads(summary_path.read_text()),
            out_dir=out_dir,
            exit_code=done.returncode,
            stdout=done.stdout,
            stderr=done.stderr,
        )
