"""``run(scene)``: the FE model of a scene, end to end (fem.md), optionally written to a directory."""
import json
from pathlib import Path

from .end_rule import time_cap
from .model import build_model
from .output import FrameWriter
from .solver import FemRunError, solve


def run(scene, out=None, progress=False):
    """Run the FE model of ``scene`` (a validated :class:`lumped.scene.Scene`).

    ``out``: directory for ``result.xdmf`` (+ ``result.h5``) and ``summary.json`` (see
    :mod:`fem.output`). Returns a :class:`fem.result.FemResult`; ``.summary()`` is the JSON dict.
    Raises :class:`fem.solver.FemRunError` (message naming time and element) if the run goes
    wrong; the frames written so far stay readable and ``summary.json`` then holds
    ``"ended_by": "error"`` and the ``"error"`` message.
    """
    model = build_model(scene)
    writer = FrameWriter(out, model.r0, model.region) if out is not None else None
    try:
        result = solve(model, scene.fem, writer=writer, progress=progress, t_max=time_cap(scene, model))
    except FemRunError as err:
        if writer is not None:
            writer.close()
            data = {"ended_by": "error", "error": str(err), "t_end": err.t, "scene": scene.to_dict(),
                    "times": list(writer.times)}
            (Path(out) / "summary.json").write_text(json.dumps(data, indent=2))
        raise
    if writer is not None:
        writer.close()
        writer.write_summary(result.summary(), scene.to_dict())
    return result
