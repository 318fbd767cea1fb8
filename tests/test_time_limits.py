"""Every test has a time limit (issue 18): a hang fails fast instead of eating CI's 90
minutes."""

import subprocess
import sys
import time


def test_the_suite_gives_every_test_a_time_limit(pytestconfig):
    assert pytestconfig.pluginmanager.hasplugin("timeout"), (
        "pytest-timeout is missing: pip install -e '.[dev]'"
    )
    assert 0 < float(pytestconfig.getini("timeout")) <= 300


def test_a_hanging_test_fails_at_its_limit(tmp_path):
    (tmp_path / "test_hang.py").write_text("import time\n\ndef test_hang():\n    time.sleep(120)\n")
    started = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-o", "timeout=2"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode != 0 and "Timeout" in run.stdout + run.stderr
    assert time.perf_counter() - started < 30
