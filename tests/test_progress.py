"""The run's clock (granflow.present.progress) on synthetic arrival times: the count of
finished units never falls, the time left follows the price of what is left corrected by the
measured rate, one short job does not extrapolate to hours, and after the first 10 % of the
work the time left is within 2x of the truth. No test reads the wall clock."""

from __future__ import annotations

import json
import os
import re

import pytest

from granflow.present import progress
from granflow.present.plan_price import PlannedJob
from granflow.present.progress import Clock, Seen, Unit


def unit(key: str, price: float, ranks: int = 1, rule: str = "simulate") -> Unit:
    return Unit(key, progress.LABELS.get(rule, progress.OTHER), price, ranks,
                PlannedJob(rule, {}, (f"{key}.out",)))


def finished(line: str) -> dict[str, int]:
    """The line's finished counts: label -> finished."""
    return {m.group(2): int(m.group(1))
            for m in re.finditer(r"(\d+) of \d+ ([a-z_ ]+?)(?:,| finished)", line)}


def left_seconds(line: str) -> int:
    m = re.search(r"about (?:(\d+)h(\d\d)m|(\d+)m(\d\d)s) left", line)
    assert m, line
    if m.group(1):
        return int(m.group(1)) * 3600 + int(m.group(2)) * 60
    return int(m.group(3)) * 60 + int(m.group(4))


def test_before_anything_ends_the_time_left_is_the_price_over_the_cores():
    clock = Clock([unit("a", 100.0), unit("b", 300.0)], cores=2, start=0.0)
    line = clock.line(now=0.0)
    # 400 core-s on 2 cores, but the 300 core-s scene alone takes 5 min
    assert line.startswith("granflow progress: 0 % of the priced work done (0 of 2 scene runs "
                           "finished), 0m00s elapsed, about 5m00s left")
    # a unit on 2 ranks longer than the rest on 2 cores: its wall is the floor
    clock = Clock([unit("a", 10.0), unit("b", 800.0, ranks=2)], cores=2, start=0.0)
    assert left_seconds(clock.line(now=0.0)) == 405


def test_the_count_never_falls_when_a_reading_loses_a_finished_unit():
    """A checkpoint's DAG update (or a file rewritten under the clock) may make a finished
    unit read as not finished, or not at all: what the line counts finished stays."""
    clock = Clock([unit("s1", 50.0), unit("s2", 50.0),
                   unit("c1", 100.0, rule="hstop_step")], cores=2, start=0.0)
    readings = [
        {"s1": Seen(True, 40.0), "c1": Seen(False, 30.0)},
        {"s1": Seen(True, 40.0), "s2": Seen(True, 60.0), "c1": Seen(True, 90.0)},
        {"s1": Seen(False, 0.0), "s2": Seen(False, 0.0), "c1": Seen(False, 0.0)},  # lost
        {},  # nothing readable at all
    ]
    counts, shares = [], []
    for t, seen in enumerate(readings):
        clock.update(seen)
        line = clock.line(now=60.0 * (t + 1))
        counts.append(sum(finished(line).values()))
        shares.append(clock.share_done())
    assert counts == [1, 3, 3, 3]
    assert shares == sorted(shares) and shares[-1] == pytest.approx(1.0)
    assert "about 0m00s left" in clock.line(now=300.0)


def test_one_short_job_does_not_extrapolate_to_hours():
    """Ten long scenes priced 600 core-s each and one short job priced 5 core-s: the short
    one ends after 20 s (4x its price), two long ones have run 20 s. The elapsed time over the
    share done would say 20 s x 6005 / 5 = 6.7 h; the truth, if the rest run at their price,
    is (6000 - 40) / 2 = 50 min."""
    units = [unit("short", 5.0)] + [unit(f"s{i}", 600.0) for i in range(10)]
    clock = Clock(units, cores=2, start=0.0)
    clock.update({"short": Seen(True, 20.0), "s0": Seen(False, 20.0), "s1": Seen(False, 20.0)})
    truth = (6000.0 - 40.0) / 2
    left = left_seconds(clock.line(now=20.0))
    assert 0.9 * truth < left < 1.1 * truth
    assert clock.rate() == pytest.approx((20.0 + 0.1 * 6005) / (5.0 + 0.1 * 6005))


def test_a_job_running_past_its_price_raises_the_rate_before_it_ends():
    """Survivors: the jobs that end first are the short ones; a long one still running at
    twice its price counts too, so the rate is not biased low."""
    clock = Clock([unit("a", 100.0), unit("b", 100.0), unit("c", 1000.0)], cores=2, start=0.0)
    clock.update({"a": Seen(True, 50.0), "b": Seen(True, 50.0), "c": Seen(False, 2000.0)})
    assert clock.rate() > 1.5
    # what is left of c is never nothing while it runs
    assert clock.left() >= progress.LEFT_FLOOR * clock.rate() * 1000.0


def _schedule(durations: list[float], cores: int) -> list[tuple[float, float]]:
    """(start, end) of each job, started in order on the first free core."""
    free = [0.0] * cores
    out = []
    for d in durations:
        i = min(range(cores), key=free.__getitem__)
        out.append((free[i], free[i] + d))
        free[i] += d
    return out


@pytest.mark.parametrize("slowdown", [0.6, 1.0, 1.6, 2.5])
def test_after_a_tenth_of_the_work_the_time_left_is_within_2x(slowdown):
    """A run of 40 jobs of 30-400 core-s whose real durations are their price times
    ``slowdown`` times a factor spread evenly over 0.5-2 (unrelated to the job's size), read
    every 60 s on 2 cores: once a tenth of the priced work is finished, the clock's time left
    is within a factor 2 of the real time left, up to the last two minutes."""
    prices = [30.0 + 37.0 * (i * 7 % 11) for i in range(40)]
    real = [p * slowdown * (0.5 + 1.5 * ((i * 37 + 11) % 40) / 39) for i, p in enumerate(prices)]
    times = _schedule(real, 2)
    end = max(e for _, e in times)
    clock = Clock([unit(f"j{i}", p) for i, p in enumerate(prices)], cores=2, start=0.0)
    ratios = []
    for t in range(60, int(end), 60):
        seen = {f"j{i}": Seen(e <= t, min(t, e) - s) for i, (s, e) in enumerate(times) if s < t}
        clock.update(seen)
        line = clock.line(now=float(t))
        done_price = sum(prices[i] for i, (_, e) in enumerate(times) if e <= t)
        if done_price >= 0.1 * sum(prices) and end - t > 120:
            ratios.append(left_seconds(line) / (end - t))
    assert len(ratios) > 20 and all(0.5 <= r <= 2.0 for r in ratios), ratios


# ---- reading the files ------------------------------------------------------------------------
def _write(path, text: str, mtime: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    os.utime(path, (mtime, mtime))


def test_observe_reads_runs_and_ends_from_files_written_since_the_start(tmp_path):
    since = 1_000_000.0
    job = PlannedJob("simulate", {"scene": "s"}, (str(tmp_path / "s" / "manifest.json"),),
                     (str(tmp_path / "logs" / "s.log"),), str(tmp_path / "bench" / "s.tsv"))
    u = Unit("scene:s", "scene runs", 100.0, 2, job)
    running: dict[str, float] = {}
    assert progress.observe([u], since, running, since + 10)["scene:s"] == Seen()
    _write(tmp_path / "bench" / "s.tsv", "s\th:m:s\n7.5\t0:00:07\n", since - 3600)  # old run
    assert progress.observe([u], since, running, since + 10)["scene:s"] == Seen()
    _write(tmp_path / "logs" / "s.log", "started\n", since + 20)
    assert progress.observe([u], since, running, since + 30)["scene:s"] == Seen(False, 0.0)
    assert progress.observe([u], since, running, since + 90)["scene:s"] == Seen(False, 120.0)
    _write(tmp_path / "bench" / "s.tsv", "s\th:m:s\n70.0\t0:01:10\n", since + 95)
    assert progress.observe([u], since, running, since + 100)["scene:s"] == Seen(True, 140.0)


def test_a_chain_is_finished_when_its_last_step_ends_it(tmp_path):
    since = 1_000_000.0
    hs, logs, bench = tmp_path / "hstop" / "c", tmp_path / "logs" / "c", tmp_path / "bench" / "c"
    _write(hs / "step~0.json", json.dumps({"status": "probing"}), since - 100)  # before
    job = PlannedJob("hstop_step", {"case": "c", "k": "1"}, (str(hs / "step~1.json"),),
                     (str(logs / "step~1.log"),), str(bench / "step~1.tsv"))
    u = Unit("chain:c", "h_stop chains", 500.0, 1, job)
    seen = progress.observe([u], since, {}, since + 10)["chain:c"]
    assert seen == Seen()
    running: dict[str, float] = {}
    for k, status in ((1, "probing"), (2, "probing")):
        _write(logs / f"step~{k}.log", "", since + 10 * k)
        _write(bench / f"step~{k}.tsv", "s\n9.0\n", since + 10 * k + 9)
        _write(hs / f"step~{k}.json", json.dumps({"status": status}), since + 10 * k + 9)
    _write(logs / "step~3.log", "", since + 40)
    seen = progress.observe([u], since, running, since + 45)["chain:c"]
    assert seen == Seen(False, 18.0)  # two steps measured, the third just seen running
    _write(bench / "step~3.tsv", "s\n9.0\n", since + 49)
    _write(hs / "step~3.json", json.dumps({"status": "converged"}), since + 49)
    assert progress.observe([u], since, running, since + 50)["chain:c"] == Seen(True, 27.0)
