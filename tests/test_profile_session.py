"""benchmarks/profile_session.py's folding of py-spy's raw stacks, on hand-written samples."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import profile_session  # a script of benchmarks/, not a package

SAMPLES = [
    "<module> (cli.py:1);_loop (runner.py:90);CooperativePipeline.tick (cooperative.py:38);"
    "Pipeline.physics (pipeline.py:80);World.step (world.py:40) 7",
    "<module> (cli.py:1);_loop (runner.py:90);CooperativePipeline.tick (cooperative.py:39) 2",
    "<module> (cli.py:1);_loop (runner.py:90);CooperativePipeline.tick (cooperative.py:41);"
    "Pipeline.physics (pipeline.py:81) 1",
    "<module> (cli.py:1);build_session (build.py:10) 50",  # outside a tick: left out
    "f (a.py:1);CooperativePipeline.tick (cooperative.py:38);g (b.py:2);g (b.py:3) 4",  # recursion
]


def test_fold_counts_inclusive_and_self_samples_inside_the_tick() -> None:
    total, inclusive, own = profile_session.fold(SAMPLES)
    assert total == 7 + 2 + 1 + 4
    assert inclusive["CooperativePipeline.tick cooperative.py"] == 14
    assert inclusive["Pipeline.physics pipeline.py"] == 8  # two lines of one function
    assert inclusive["g b.py"] == 4  # a recursive function counted once per sample
    assert own == {
        "World.step world.py": 7,
        "CooperativePipeline.tick cooperative.py": 2,
        "Pipeline.physics pipeline.py": 1,
        "g b.py": 4,
    }
    assert "build_session build.py" not in inclusive
