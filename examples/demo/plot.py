"""The demo's plot: shape-key curves with the feasible band of their keys (matplotlib, Agg)."""

from __future__ import annotations


def plot_channels(channels, path, fps, frame_range, marker_frame=None, title=None, actions=(),
                  cues=()):
    """Write a PNG with one row per channel.

    channels: list of dicts with
        name      the shape key
        frames    frames at which the curve was evaluated
        values    the F-curve's value there (what Blender plays, Bezier in-betweens included)
        keys      [(frame, value)] of the keyframes (the CPs)
        feasible  [(tmin, tmax, vmin, vmax)] per key: where the key may be dragged while the
                  other keys are held (the band the add-on draws), or None
        domain    (lo, hi) of the channel's value domain
    actions: [(start_frame, end_frame, label)] of the expression actions, drawn as spans.
    cues: [(start_frame, end_frame, shape)] of a lip-sync track, drawn as labelled bands on the
          mouth rows (jaw*, mouth* other than smiles).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    n = len(channels)
    fig, axes = plt.subplots(n, 1, figsize=(10, 1.35 * n + 1.0), sharex=True, squeeze=False)
    axes = axes[:, 0]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, ch, colour in zip(axes, channels, colours * 4):
        lo, hi = ch.get("domain", (0.0, 1.0))
        feas = ch.get("feasible")
        if feas:
            kt = [k[0] for k in ch["keys"]]
            vmin = [f[2] for f in feas]
            vmax = [f[3] for f in feas]
            ax.fill_between(kt, vmin, vmax, color=colour, alpha=0.16, linewidth=0,
                            label="feasible band (where each key may be dragged, others held)")
            f0, f1 = frame_range
            for (tmin, tmax, v0, v1) in feas:
                tmin, tmax = max(tmin, f0), min(tmax, f1)
                ax.add_patch(Rectangle((tmin, v0), max(tmax - tmin, 0.3), max(v1 - v0, 0.004),
                                       fill=False, edgecolor=colour, alpha=0.55, linewidth=0.7))
        for a0, a1, _label in actions:
            ax.axvspan(a0, a1, color="0.5", alpha=0.06, linewidth=0)
        if cues and ch["name"].startswith(("jaw", "mouthClose", "mouthFunnel", "mouthPucker")):
            for k, (c0, c1, shape) in enumerate(cues):
                ax.axvspan(c0, c1, ymin=0.0, ymax=0.14, color=("tab:orange", "tab:olive")[k % 2],
                           alpha=0.35, linewidth=0)
                ax.text((c0 + c1) / 2, 0.02, shape, transform=ax.get_xaxis_transform(),
                        ha="center", va="bottom", fontsize=6, color="0.15")
        ax.plot(ch["frames"], ch["values"], color=colour, linewidth=1.6, label="curve")
        if ch["keys"]:
            ax.plot([k[0] for k in ch["keys"]], [k[1] for k in ch["keys"]], "o", color=colour,
                    markersize=3.5, markeredgecolor="black", markeredgewidth=0.4, label="keys")
        if marker_frame is not None:
            ax.axvline(marker_frame, color="black", linewidth=0.8, linestyle=":")
        pad = 0.06 * (hi - lo)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_xlim(*frame_range)
        ax.axhline(lo, color="0.6", linewidth=0.5)
        ax.axhline(hi, color="0.6", linewidth=0.5, linestyle="--")
        ax.set_ylabel(ch["name"], rotation=0, ha="right", va="center", fontsize=9)
        ax.tick_params(labelsize=8)
        ax.grid(True, axis="x", alpha=0.25)
    ax0 = axes[0]
    for k, (a0, a1, label) in enumerate(sorted(actions)):
        ax0.text((a0 + a1) / 2, 1.03 + 0.16 * (k % 2), label, transform=ax0.get_xaxis_transform(),
                 ha="center", va="bottom", fontsize=8, color="0.3")
    axes[-1].set_xlabel("frame (%g fps)" % fps)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0.03, 1, 0.97 if title else 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
