#!/usr/bin/env python3
"""Strong scaling of kdem on this machine: a fixed problem on ranks x threads (docs/performance.md).

  perf/strong_scaling.py [--bin BUILD/perf/kdem_strong_scaling] [--n 262144 | --lattice 32]
                         [--steps 200] [--warm 50] [--configs 1x1,1x2,2x1] [--repeat 1]

Runs `mpiexec -n R kdem_strong_scaling ... --kokkos-threads=T` for every R x T and prints one
JSON object: each configuration's throughput (particle-steps/s), its parallel efficiency
E = (throughput / throughput of 1x1) / (R T), and the time shares of its loop (comm, pair,
neighbour, rest) from Simulation::step_times(). The target: 2x1 >= 85 %.
On a loaded machine the efficiencies say little: run it on a quiet one.
"""
import argparse
import json
import os
import subprocess
import sys


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(here, "..", "build", "perf", "kdem_strong_scaling"))
    ap.add_argument("--mpiexec", default="mpiexec")
    ap.add_argument("--n", type=int, default=0, help="peer data dense_N.data (e.g. 262144)")
    ap.add_argument("--lattice", type=int, default=0, help="built-in lattice of n^3 grains instead")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--warm", type=int, default=50)
    ap.add_argument("--configs", default="1x1,1x2,2x1", help="ranks x threads, comma separated")
    ap.add_argument("--repeat", type=int, default=1, help="runs per configuration; the fastest counts")
    a = ap.parse_args()
    scene = ["--n", str(a.n)] if a.n else ["--lattice", str(a.lattice or 32)]
    env = dict(os.environ)
    env.update({"OMP_PROC_BIND": "false", "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
                "OMPI_MCA_rmaps_base_oversubscribe": "1"})
    results = []
    for cfg in a.configs.split(","):
        ranks, threads = (int(v) for v in cfg.lower().split("x"))
        env["OMP_NUM_THREADS"] = str(threads)
        # --bind-to none: the ranks' threads must not all be pinned to one core.
        cmd = [a.mpiexec, "-n", str(ranks), "--bind-to", "none", a.bin] + scene + [
            "--steps", str(a.steps), "--warm", str(a.warm), "--kokkos-threads=%d" % threads]
        best = None
        for _ in range(a.repeat):
            print("$ OMP_NUM_THREADS=%d %s" % (threads, " ".join(cmd)), file=sys.stderr, flush=True)
            p = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, text=True)
            if p.returncode != 0:
                sys.exit("strong_scaling: %s failed (exit %d)" % (cfg, p.returncode))
            r = json.loads(p.stdout.strip().splitlines()[-1])
            if best is None or r["particle_steps_per_second"] > best["particle_steps_per_second"]:
                best = r
        best["config"] = cfg
        results.append(best)
    base = next((r for r in results if r["ranks"] == 1 and r["threads"] == 1), None)
    rows = []
    for r in results:
        row = {"config": r["config"], "ranks": r["ranks"], "threads": r["threads"], "grid": r["grid"],
               "N": r["N"], "steps": r["steps"], "wall_seconds": r["wall_seconds"],
               "particle_steps_per_second": r["particle_steps_per_second"],
               "time_share": {k: v["share_mean"] for k, v in r["time"].items()},
               "ghosts_per_rank": r["per_rank"]["ghosts_mean"],
               "update_bytes_per_step_per_rank": r["per_rank"]["update_bytes_per_step_mean"]}
        if base:
            cores = r["ranks"] * r["threads"]
            row["speedup"] = r["particle_steps_per_second"] / base["particle_steps_per_second"]
            row["parallel_efficiency"] = row["speedup"] / cores
        rows.append(row)
    load = None
    try:
        load = float(open("/proc/loadavg").read().split()[0])
    except OSError:
        pass
    print(json.dumps({"benchmark": "strong_scaling", "scene": results[0]["source"], "N": results[0]["N"],
                      "load_average_at_end": load, "results": rows, "raw": results}, indent=1))


if __name__ == "__main__":
    main()
