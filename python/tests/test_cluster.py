"""A Monte Carlo study as shards on a Dask cluster (hyservo.cluster, python3-distributed) and
MonteCarloResult.write: the files cmp-identical to what `hyservo montecarlo` writes for the
whole study on one machine."""
import filecmp
import os
import subprocess

import pytest

import hyservo
import hyservo.cluster

distributed = pytest.importorskip("distributed")
pytestmark = pytest.mark.filterwarnings("ignore:make_current is deprecated:DeprecationWarning")

BIN = os.environ["HYSERVO_BIN"]
ROBUST = os.path.join(os.environ["HYSERVO_SOURCE_DIR"], "scenarios", "robust-case1.toml")
ARGS = dict(samples=12, seed=5, controllers=["srise", "rise", "pid"])


@pytest.fixture(scope="module")
def cli_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "mc"
    subprocess.run([BIN, "montecarlo", ROBUST, "--samples", "12", "--seed", "5", "--controller",
                    "srise,rise,pid", "--threads", "2", "--out", str(out), "--quiet"],
                   check=True)
    return out


def same_files(a, b):
    for name in ("montecarlo.json", "samples.csv"):
        assert filecmp.cmp(a / name, b / name, shallow=False), name


def test_write_gives_the_cli_files(cli_study, tmp_path):
    mc = hyservo.montecarlo(hyservo.load_scenario(ROBUST), threads=1, **ARGS)
    mc.write(tmp_path / "py")
    same_files(tmp_path / "py", cli_study)
    with pytest.raises(FileExistsError, match="montecarlo.json already exists"):
        mc.write(tmp_path / "py")
    written = (tmp_path / "py" / "samples.csv").read_bytes()
    assert written == (cli_study / "samples.csv").read_bytes()
    assert sorted(p.name for p in (tmp_path / "py").iterdir()) == ["montecarlo.json",
                                                                  "samples.csv"]  # no temporary
    shard = hyservo.montecarlo(hyservo.load_scenario(ROBUST), shard="1/2", **ARGS)
    with pytest.raises(ValueError, match="merge the shards first"):
        shard.write(tmp_path / "shard")
    assert not (tmp_path / "shard").exists()


def test_dask_shards_merge_to_the_whole_study(cli_study, tmp_path):
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        mc = hyservo.cluster.montecarlo(client, hyservo.load_scenario(ROBUST), shards=5, **ARGS)
        with pytest.raises(ValueError, match="shards must be 1 or more"):
            hyservo.cluster.montecarlo(client, hyservo.load_scenario(ROBUST), shards=0)
    mc.write(tmp_path / "dask")
    same_files(tmp_path / "dask", cli_study)
