#!/usr/bin/env python3
"""Figures of an `ngf bench episodes` run, as PNG and SVG, from its results folder.

  fig4_ap_vs_step.{png,svg}       AP against the step per split and policy (paper Fig. 4);
                                  all_views as a dashed line at its value.
  fig9_trajectories_scene_N.{png,svg}  top-down camera paths of every policy on scene N (Fig. 9).

Reads DIR/curves.csv and DIR/episodes.csv (written by the benchmark's report or --merge).
Needs Debian's python3-matplotlib (`bash scripts/setup.sh --tools`).

  python3 tools/plot_episodes.py DIR [--scene 100] [--out DIR]
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ORDER = ["graspness_inconsistency", "random", "close_loop", "affordance", "activenerf",
         "weight_entropy", "all_views"]
LABELS = {"graspness_inconsistency": "Ours (graspness inconsistency)", "random": "Random",
          "close_loop": "Close-loop NBV", "affordance": "ACE-NBV (surrogate)",
          "activenerf": "ActiveNeRF (variant)", "weight_entropy": "Uncertainty policy",
          "all_views": "All views", "ours_net_at_160x90": "Ours, network at 160x90"}
SPLITS = ["test_seen", "test_similar", "test_novel"]


def rank(policy):
    return ORDER.index(policy) if policy in ORDER else len(ORDER)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def save(fig, out, stem):
    for ext in ("png", "svg"):
        path = os.path.join(out, f"{stem}.{ext}")
        fig.savefig(path, dpi=150, bbox_inches="tight")
        print("wrote", path)
    plt.close(fig)


def plot_curves(rows, out):
    splits = [s for s in SPLITS if any(r["split"] == s for r in rows)]
    splits += sorted({r["split"] for r in rows} - set(splits))
    fig, axes = plt.subplots(1, len(splits), figsize=(5 * len(splits), 4), squeeze=False)
    for ax, split in zip(axes[0], splits):
        mine = [r for r in rows if r["split"] == split]
        last = max(int(r["step"]) for r in mine)
        for policy in sorted({r["policy"] for r in mine}, key=rank):
            pts = sorted((int(r["step"]), float(r["ap"]), int(r["episodes"]))
                         for r in mine if r["policy"] == policy)
            label = f"{LABELS.get(policy, policy)} ({pts[-1][2]})"
            if policy == "all_views":
                ax.axhline(pts[-1][1], color="black", linestyle="--", label=label)
            else:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", markersize=3,
                        label=label, linewidth=2.5 if policy == ORDER[0] else 1.2)
        ax.set_title(split.replace("_", " "))
        ax.set_xlabel("planning step")
        ax.set_ylabel("AP (%)")
        ax.set_xlim(0, last)
        ax.grid(alpha=0.3)
    axes[0][-1].legend(fontsize=7, loc="lower right")
    save(fig, out, "fig4_ap_vs_step")


def plot_trajectories(rows, scene, out):
    mine = [r for r in rows if int(r["scene"]) == scene and r["policy"] != "all_views"]
    if not mine:
        print(f"no episodes of scene {scene}", file=sys.stderr)
        return
    policies = sorted({r["policy"] for r in mine}, key=rank)
    fig, ax = plt.subplots(figsize=(6, 6))
    for policy in policies:
        steps = sorted((int(r["step"]), float(r["x"]), float(r["y"])) for r in mine
                       if r["policy"] == policy and int(r["view"]) >= 0)
        xs, ys = [s[1] for s in steps], [s[2] for s in steps]
        ax.plot(xs, ys, marker="o", markersize=4, label=LABELS.get(policy, policy),
                linewidth=2.5 if policy == ORDER[0] else 1.2)
    start = sorted(mine, key=lambda r: int(r["step"]))[0]
    ax.plot([float(start["x"])], [float(start["y"])], "ks", markersize=9, fillstyle="none",
            label="start view")
    ax.plot([0], [0], "k+", markersize=12, label="table centre")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, table frame)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"scene {scene}: camera centres seen from above")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    save(fig, out, f"fig9_trajectories_scene_{scene}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dir", help="results folder of ngf bench episodes")
    p.add_argument("--scene", type=int, default=100, help="scene of the trajectory figure")
    p.add_argument("--out", help="folder for the figures (default: DIR)")
    a = p.parse_args()
    out = a.out or a.dir
    os.makedirs(out, exist_ok=True)
    plot_curves(read_csv(os.path.join(a.dir, "curves.csv")), out)
    plot_trajectories(read_csv(os.path.join(a.dir, "episodes.csv")), a.scene, out)


if __name__ == "__main__":
    main()
