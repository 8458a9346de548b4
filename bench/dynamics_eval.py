"""Learned vs physics inverse dynamics of the simulated WAM, evaluated honestly.

Records the seed's single-joint and multi-joint set-point datasets and an unseen Fourier
trajectory on the MuJoCo WAM (drive train and sensor noise of uvs.dynamics.plant), trains every
model with 3 seeds on a split by trajectory segment, reproduces the seed's shuffled split for its
network beside it, prints tables in the layout of the seed's Table 4.1 and per-joint errors, and
writes docs/dynamics_prediction.png (predicted vs measured torque on the Fourier test).

    .venv/bin/python bench/dynamics_eval.py                 # full: ~15-20 min on 2 cores
    .venv/bin/python bench/dynamics_eval.py --setpoints 150 --single 150 --seeds 2   # quick
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from uvs.dynamics.dataset import save_dataset
from uvs.dynamics.evaluation import (
    joint_table,
    plot_prediction,
    run_trial,
    segment_split,
    shuffled_split,
    table_41,
)
from uvs.dynamics.excitation import fourier_trajectory, gaussian_setpoints
from uvs.dynamics.plant import SimulatedWam
from uvs.dynamics.recording import record_fourier, record_setpoints
from uvs.dynamics.samples import samples_from
from uvs.robots import wam7

MODELS = ("mean", "linear", "physics", "mlp", "mlp_acc", "hybrid")
GOALS = "goals: best segment-split NRMSE <= 2 %, Fourier <= 3 %; hybrid < physics < seed's mlp"


def record(args: argparse.Namespace):
    robot = wam7()
    rng = np.random.default_rng(args.seed)
    multi = gaussian_setpoints(robot, rng, args.setpoints)
    single = gaussian_setpoints(robot, rng, args.single, joint=args.joint - 1)
    fourier = fourier_trajectory(robot, rng, speed=0.5)
    data = {
        "multi-joint": record_setpoints(SimulatedWam(robot), multi, rng=rng, progress=True),
        "single-joint": record_setpoints(SimulatedWam(robot), single, rng=rng, progress=True),
        "fourier": record_fourier(
            SimulatedWam(robot), fourier, args.fourier_seconds, rng=rng, progress=True
        ),
    }
    if args.save_data:
        for name, d in data.items():
            save_dataset(d, Path(args.save_data) / f"{name}.json.gz")
    return robot, data


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--setpoints", type=int, default=1000, help="multi-joint set-points")
    p.add_argument("--single", type=int, default=1000, help="single-joint set-points")
    p.add_argument("--joint", type=int, default=2, help="the single-joint dataset's joint (1-7)")
    p.add_argument("--fourier-seconds", type=float, default=120.0)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--seed", type=int, default=0, help="recording seed")
    p.add_argument("--epochs", type=int, default=100, help="networks' max epochs")
    p.add_argument("--models", nargs="+", default=list(MODELS), choices=MODELS)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--docs", default="docs", help="where the PNGs go")
    p.add_argument("--save-data", default=None, help="also write the datasets here (.json.gz)")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    start = time.perf_counter()
    robot, data = record(args)
    print(
        f"recorded {', '.join(f'{k} {len(v)}' for k, v in data.items())} samples "
        f"in {time.perf_counter() - start:.0f} s"
    )
    samples = {name: samples_from(d) for name, d in data.items()}
    extra = {"fourier": samples["fourier"]}
    net = {"max_epochs": args.epochs}
    trials, best_models = [], {}
    for name in ("single-joint", "multi-joint"):
        s = samples[name]
        for seed in range(args.seeds):
            splits = {"segment": segment_split([len(s)], np.random.default_rng([seed, 1]))}
            splits["shuffled"] = shuffled_split(len(s), np.random.default_rng([seed, 2]))
            for split_name, split in splits.items():
                kinds = args.models if split_name == "segment" else ["mlp"]
                for kind in kinds:
                    trial, model = run_trial(
                        kind,
                        robot,
                        s,
                        split,
                        seed,
                        extra=extra if name == "multi-joint" else None,
                        config=net if kind in ("mlp", "mlp_acc", "hybrid") else None,
                        labels=(name, split_name),
                    )
                    trials.append(trial)
                    print(
                        f"  {name:<13}{split_name:<9}{kind:<8} seed {seed}: "
                        f"test {trial.scores['test'].nrmse.mean():6.2f} %"
                        + (
                            f", fourier {trial.scores['fourier'].nrmse.mean():6.2f} %"
                            if "fourier" in trial.scores
                            else ""
                        )
                        + f" ({trial.fit_seconds:.0f} s fit)",
                        flush=True,
                    )
                    if name == "multi-joint" and split_name == "segment" and seed == 0:
                        best_models[kind] = model
    print()
    print(
        table_41(
            trials,
            "test",
            "Range-NRMSE (%) of predicted torques on held-out data "
            "(Table 4.1 layout; seed's network on the seed's shuffled split and by segment)",
        )
    )
    print()
    print(
        table_41(
            [t for t in trials if "fourier" in t.scores],
            "fourier",
            "Range-NRMSE (%) on the unseen Fourier trajectory (trained on multi-joint)",
        )
    )
    print()
    print("Per joint, multi-joint segment split, test (mean of seeds):")
    print(joint_table([t for t in trials if t.dataset == "multi-joint" and t.split == "segment"]))
    print()
    print("Per joint, unseen Fourier trajectory:")
    print(
        joint_table(
            [t for t in trials if "fourier" in t.scores and t.split == "segment"], "fourier"
        )
    )
    fit = [t.fit_seconds for t in trials if t.model == "mlp" and t.dataset == "multi-joint"]
    print(f"\nseed's network on {args.setpoints} set-points: fit {np.mean(fit):.0f} s (mean)")
    print(GOALS)
    docs = Path(args.docs)
    docs.mkdir(parents=True, exist_ok=True)
    f, t = samples["fourier"], data["fourier"].time
    window = t < min(20.0, t[-1])
    shown = {
        k: m.predict(f.take(np.flatnonzero(window)))
        for k, m in best_models.items()
        if k in ("mlp", "physics", "hybrid")
    }
    plot_prediction(t[window], f.tau[window], shown, str(docs / "dynamics_prediction.png"))
    print(f"wrote {docs / 'dynamics_prediction.png'}; total {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
