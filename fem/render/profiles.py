"""The radial profiles (matplotlib): a field against the current radius at several times, with the
lumped model's uniform-compaction value for the same scene as a dashed line of the same colour."""
import numpy as np

from base import outputs

from .fields import FIELDS, bar_title


def render_profiles(result, field_name, frames, out, reference=None, note=None, max_lines=8):
    """The field against the current radius at the frames' times (at most ``max_lines`` of them)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    field = FIELDS[field_name]
    if len(frames) > max_lines:
        frames = [frames[i] for i in np.linspace(0, len(frames) - 1, max_lines).round().astype(int)]
    fig, ax = plt.subplots(figsize=(8.0, 5.0), dpi=100)
    colours = plt.cm.plasma(np.linspace(0.0, 0.85, max(len(frames), 2)))
    cells = result.cells
    elements_powder = result.elements_powder
    drew_ref = False
    for frame, c in zip(frames, colours, strict=False):
        label = f"t = {frame.t * 1e6:.4g} us"
        if field.center == "point":
            last = len(result.r0) if field.shell else cells[elements_powder - 1, 1] + 1
            order = np.argsort(frame.r[:last])
            ax.plot(frame.r[:last][order] * 1e3, frame.values[:last][order] * field.scale, color=c,
                    label=label)
        else:
            ne = len(cells) if field.shell else elements_powder
            edges = np.r_[frame.r[cells[:ne, 0]], frame.r[cells[ne - 1, 1]]] * 1e3
            ax.stairs(frame.values[:ne] * field.scale, edges, color=c, label=label, linewidth=1.6,
                      baseline=None)
        if reference is not None:
            prof = reference.profile(field_name, frame.t)
            if prof is not None:
                ax.plot(prof[0] * 1e3, prof[1] * field.scale, "--", color=c, linewidth=1.2, alpha=0.9)
                drew_ref = True
        if elements_powder < len(cells):
            ax.axvline(frame.r[cells[elements_powder - 1, 1]] * 1e3, color=c, linestyle=":", linewidth=0.8)
    if reference is None and note:
        ax.text(0.01, 0.01, f"no reference: {note}", transform=ax.transAxes, fontsize=7, color="grey")
    elif reference is not None and not drew_ref:
        ax.text(0.01, 0.01, f"no lumped counterpart of {field_name}", transform=ax.transAxes, fontsize=7,
                color="grey")
    ax.set_xlabel("current radius r [mm]"
                  + ("  (dotted: powder/shell interface)" if elements_powder < len(cells) else ""))
    ax.set_ylabel(bar_title(field))
    lines = [result.summary_text()]
    if reference is not None and reference.rho_end is not None:
        lines.append(f"lumped: rho_end {reference.rho_end * 1e-3:.4g} g/cm^3"
                     + (f", ended by {reference.ended_by}" if reference.ended_by else ""))
    ax.set_title("\n".join([result.title] + [x for x in lines if x]), fontsize=8)
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    if drew_ref:
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], color="black", linestyle="--", linewidth=1.2))
        labels.append("lumped model, uniform compaction (same colour: same time)")
    ax.legend(handles, labels, fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(out, format="png", metadata=outputs.stamp("fem render"))  # a derived name: ours
    plt.close(fig)
    return out
