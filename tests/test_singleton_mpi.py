"""A one-rank LIGGGHTS runs as an Open MPI singleton without its daemon: same results."""

from __future__ import annotations

import pytest

from granflow.engine import collision, liggghts_run
from granflow.model.material import Material


def test_one_rank_gets_the_singleton_settings():
    env = liggghts_run.environment(1, {"PATH": "/bin"})
    assert env["PATH"] == "/bin"
    assert {k: env[k] for k in liggghts_run.SINGLETON_MPI} == liggghts_run.SINGLETON_MPI


def test_more_ranks_and_the_users_own_values_are_left_alone():
    assert not set(liggghts_run.environment(2, {})) & set(liggghts_run.SINGLETON_MPI)
    env = liggghts_run.environment(1, {"OMPI_MCA_pml": "ucx"})
    assert env["OMPI_MCA_pml"] == "ucx"
    assert env["OMPI_MCA_btl"] == liggghts_run.SINGLETON_MPI["OMPI_MCA_btl"]


@pytest.mark.liggghts
def test_a_collision_is_the_same_with_and_without_them(liggghts_available, tmp_path,
                                                      monkeypatch):
    """Byte-identical trajectories: the transport of a lone rank changes no number."""
    material = Material()
    with_them = collision.measure_restitution(material, 5e-6, 1.0, workdir=tmp_path / "on")
    monkeypatch.setattr(liggghts_run, "SINGLETON_MPI", {})
    for key in ("OMPI_MCA_ess_singleton_isolated", "OMPI_MCA_pml", "OMPI_MCA_btl"):
        monkeypatch.delenv(key, raising=False)
    without = collision.measure_restitution(material, 5e-6, 1.0, workdir=tmp_path / "off")
    assert with_them == without
    assert (tmp_path / "on" / "collision.txt").read_bytes() == \
        (tmp_path / "off" / "collision.txt").read_bytes()
