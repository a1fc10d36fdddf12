"""A real dask.distributed LocalCluster on loopback: its executor and its Client give the
results of the built-in map, and ``alys sweep --scheduler`` connects to it."""
from __future__ import annotations

import json

import pytest

from alys.numerics.sweeps import sweep

distributed = pytest.importorskip("dask.distributed", reason="dask.distributed is not installed "
                                                              "(pip install 'alys[dask]')")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1",
                                       dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def numbers(result):
    return [{k: v for k, v in r.items()} for r in result.results]


def test_dask_executor_and_client_equal_the_builtin_map(tmp_path, lattice_scene, client):
    serial = sweep(lattice_scene, tmp_path / "serial.sqlite", progress=False)
    executor = sweep(lattice_scene, tmp_path / "executor.sqlite", pool=client.get_executor(), progress=False)
    direct = sweep(lattice_scene, tmp_path / "client.sqlite", pool=client, progress=False)
    assert executor.computed == direct.computed == 4 and executor.executor == direct.executor == "submit"
    assert numbers(executor) == numbers(serial) == numbers(direct)


def test_cli_scheduler(tmp_path, mean_field_scene, client, toml, capsys, monkeypatch):
    import alys.cli
    import alys.cli.sweep
    if alys.cli.sweep not in alys.cli.COMMANDS:
        monkeypatch.setattr(alys.cli, "COMMANDS", [*alys.cli.COMMANDS, alys.cli.sweep])
    scene = tmp_path / "scene.toml"
    scene.write_text(toml(mean_field_scene))
    status = alys.cli.main(["sweep", str(scene), "--store", str(tmp_path / "s.sqlite"), "--json",
                            "--scheduler", client.scheduler.address])
    doc = json.loads(capsys.readouterr().out)
    assert status == 0 and doc["computed"] == 4 and len(doc["results"]) == 12
    serial = sweep(mean_field_scene, tmp_path / "serial.sqlite", progress=False)
    assert doc["results"] == json.loads(json.dumps(serial.to_json()))["results"]
