"""``deckland bench --ray``: the jobs as Ray tasks give the local bench's results; without
Ray installed the option says how to get it, and without ``--ray`` nothing imports Ray."""

import subprocess
import sys

import pytest

from deckland.bench.runner import run_bench

AGENTS = ["random", "expert"]


def test_a_ray_bench_gives_the_local_benchs_results():
    pytest.importorskip("ray", reason="the ray extra (scripts/test.sh installs it)")
    # Two agents × the landing suite's two tests, three episodes each.
    local = run_bench(AGENTS, ["landing"], episodes=3, workers=1, progress=False)
    on_ray = run_bench(AGENTS, ["landing"], episodes=3, progress=False, ray="local")
    assert len(local) == 4 and {r["agent"] for r in local} == set(AGENTS)
    assert on_ray == local


def test_without_ray_the_option_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(ValueError, match=r"--ray needs Ray, which is not installed: pip install"):
        run_bench(["random"], ["landing"], episodes=1, progress=False, ray="local")
    with pytest.raises(ValueError, match="--workers sets the local pool and --ray"):
        run_bench(["random"], ["landing"], episodes=1, progress=False, ray="local", workers=2)


def test_without_the_option_nothing_imports_ray(tmp_path):
    code = (
        "import sys\n"
        "from deckland.bench.runner import run_bench\n"
        "run_bench(['random'], ['landing'], episodes=1, workers=1, progress=False)\n"
        "assert 'ray' not in sys.modules, 'ray was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path)
