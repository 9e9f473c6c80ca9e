"""A Monte Carlo study split into shards that run as tasks on a Dask cluster
(dask.distributed: Debian's python3-distributed), merged into the study one whole run gives.

    from dask.distributed import Client, LocalCluster
    import hyservo, hyservo.cluster
    with Client(LocalCluster(n_workers=2, threads_per_worker=1)) as client:
        mc = hyservo.cluster.montecarlo(client, hyservo.load_scenario("robust-case1"), shards=8)
    mc.write("results/mc")        # montecarlo.json and samples.csv, as `hyservo montecarlo`

Each task is `hyservo.montecarlo(scenario, ..., shard="I/N")` on a worker (the scenario goes as a
value: it pickles as its text and overrides), which returns the shard's result with its partial;
`hyservo.merge` checks and combines them (one study, every sample once, each draw re-derived from
the scenario) into the same numbers, bit for bit, as one run on one machine.
"""
from . import _scenario
from .studies import merge
from .studies import montecarlo as _montecarlo


def _shard(scenario, samples, seed, threads, shard, controllers):
    return _montecarlo(scenario, samples=samples, seed=seed, threads=threads, shard=shard,
                       controllers=controllers)


def montecarlo(client, scenario, shards, samples=None, seed=None, controllers=None, threads=1):
    """The study of hyservo.montecarlo(scenario, samples, seed, controllers=...) as `shards`
    tasks submitted to `client` (a dask.distributed.Client), each running its shard on `threads`
    threads of its worker; waits for them and returns the merged MonteCarloResult. A task that
    fails raises its error here (dask re-raises it)."""
    scenario = _scenario(scenario, "cluster.montecarlo")
    shards = int(shards)
    if shards < 1:
        raise ValueError("cluster.montecarlo: shards must be 1 or more (got %d)" % shards)
    futures = [client.submit(_shard, scenario, samples, seed, int(threads),
                             "%d/%d" % (i + 1, shards), controllers, pure=False)
               for i in range(shards)]
    return merge(client.gather(futures), scenario)
