"""Plots of flights and studies, in the form of the thesis's figures. They read logs, never
simulate, so any flight or run can be re-plotted."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from deckland import files


def pyplot():
    """matplotlib's pyplot on the Agg backend: plots are written to files, on machines
    without a screen too."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(plt, fig, path: Path) -> Path:
    """Lay out, write and close ``fig`` (closing frees its memory in long runs)."""
    fig.tight_layout()
    try:
        with files.atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return path


def rate_axes(axes, xlabel: str, ylabel: str) -> None:
    """Label ``axes`` of rates in [0, 1] against steps or minutes, with a grid and a legend."""
    axes.set_xlabel(xlabel)
    axes.set_ylabel(ylabel)
    axes.set_ylim(0, 1.02)
    axes.grid(alpha=0.3)
    axes.legend(fontsize=8, loc="lower right")


def flight_plots(log, out: str | Path, title: str) -> list[Path]:
    """Trajectory (3-D and top view), velocity/yaw profile, commands against offsets."""
    plt = pyplot()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(log.time)
    uav = np.asarray(log.uav)
    pad = np.asarray(log.pad)
    vel = np.asarray(log.uav_velocity)
    cmd = np.asarray(log.command)
    off = np.asarray(log.offset)
    seen = np.asarray(log.seen, bool)
    paths = []

    fig = plt.figure(figsize=(11, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(uav[:, 0], uav[:, 1], uav[:, 2], color="tab:blue", label="UAV")
    ax.plot(pad[:, 0], pad[:, 1], pad[:, 2], color="tab:red", label="platform")
    ax.scatter(*uav[-1, :3], color="tab:blue", marker="v")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot(uav[:, 0], uav[:, 1], color="tab:blue", label="UAV")
    ax2.plot(pad[:, 0], pad[:, 1], color="tab:red", label="platform")
    ax2.scatter(uav[~seen, 0], uav[~seen, 1], s=6, color="tab:orange", label="marker not seen")
    ax2.scatter(uav[0, 0], uav[0, 1], color="k", marker="o", label="start")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set_xlabel("x [m]")
    ax2.set_ylabel("y [m]")
    ax2.set_title("top view")
    ax2.legend(fontsize=8)
    fig.suptitle(f"{title}: trajectories")
    paths.append(save(plt, fig, out / "trajectory.png"))

    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for k, name in enumerate(("vx", "vy", "vz")):
        axes[0].plot(t, vel[:, k], label=name)
    axes[0].set_ylabel("velocity [m/s]")
    axes[0].legend(ncol=3, fontsize=8)
    axes[1].plot(t, np.degrees(uav[:, 3]), color="tab:purple")
    axes[1].set_ylabel("yaw [°]")
    axes[2].plot(t, uav[:, 2] - pad[:, 2], label="height above the deck")
    axes[2].plot(t, np.degrees(pad[:, 3]), label="deck roll [°]", alpha=0.7)
    axes[2].plot(t, np.degrees(pad[:, 4]), label="deck pitch [°]", alpha=0.7)
    axes[2].set_xlabel("time [s]")
    axes[2].legend(fontsize=8)
    fig.suptitle(f"{title}: UAV profile")
    paths.append(save(plt, fig, out / "profile.png"))

    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    pairs = (
        ("pitch command", 1, "forward offset [m]", 0),
        ("roll command", 0, "left offset [m]", 1),
        ("gaz command", 3, "vertical offset [m]", 2),
    )
    for ax, (cname, ci, oname, oi) in zip(axes, pairs, strict=True):
        ax.plot(t, cmd[:, ci], label=cname)
        ax.plot(t, off[:, oi], label=oname, alpha=0.8)
        ax.fill_between(
            t, -1, 1, where=~seen, color="tab:orange", alpha=0.12, step="mid", label="marker lost"
        )
        ax.set_ylim(-1.1, 1.1)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{title}: controller commands against visual offsets")
    paths.append(save(plt, fig, out / "commands.png"))
    return paths


def marker_study_plot(sizes_cm, distances, out: str | Path, thesis=None) -> Path:
    """Largest detection distance against marker side, beside the thesis's table 4.1."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(sizes_cm, distances, "o-", label="deckland (simulated front camera)")
    if thesis is not None:
        ax.plot(list(thesis), list(thesis.values()), "s--", label="thesis table 4.1")
    ax.set_xlabel("marker side [cm]")
    ax.set_ylabel("largest detection distance [m]")
    ax.grid(alpha=0.3)
    ax.legend()
    return save(plt, fig, Path(out))


def trajectory_plot(trajectory, pads, path: Path, title: str) -> Path:
    """3-D path and top view of one landing, the pad's positions beside it."""
    plt = pyplot()
    fig = plt.figure(figsize=(11, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*trajectory.T, color="tab:blue", label="drone")
    ax.scatter(*pads[-1], color="tab:red", s=40, label="pad at touchdown")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=8)
    top = fig.add_subplot(1, 2, 2)
    top.plot(trajectory[:, 0], trajectory[:, 1], color="tab:blue")
    top.scatter(trajectory[0, 0], trajectory[0, 1], color="tab:green", label="start")
    top.scatter(pads[:, 0], pads[:, 1], color="tab:red", s=8, label="pad")
    top.set_aspect("equal")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.legend(fontsize=8)
    fig.suptitle(title)
    return save(plt, fig, path)
