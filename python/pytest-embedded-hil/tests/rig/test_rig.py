# The rig fixture: route 1 driven by the repository's example ESP-IDF app (virtual clock, seed 1),
# its summary.json parsed; a scenario that does not load is hil-runner's message.
from pathlib import Path

import pytest
from pytest_embedded_hil.rig import RigError

ROOT = Path(__file__).resolve().parents[4]


def test_route1_with_the_example_idf_app(rig) -> None:
    run = rig.run(
        ROOT / 'fixtures/scenarios/idf-route1.toml',
        firmware=f'idf:{ROOT / "idf-host/examples/robotat-idf-app"}',
    )
    assert run.exit_code == 0, run.stderr
    assert run.verdict == 'passed'
    assert run.summary['completed'] is True
    assert run.summary['clock'] == 'virtual'
    assert 0 < run.summary['cross_track_error_m']['mean'] <= 0.08
    assert (run.out_dir / 'trace.jsonl').stat().st_size > 0


def test_a_scenario_that_does_not_load_is_an_error(rig, tmp_path) -> None:
    bad = tmp_path / 'bad.toml'
    bad.write_text('duration = "long"\n')
    with pytest.raises(RigError, match='bad.toml'):
        rig.run(bad)
