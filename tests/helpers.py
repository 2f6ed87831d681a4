"""Helpers shared by the tests (imported as ``helpers``: pytest's ``pythonpath`` puts tests/ on the path)."""
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def scene_dict(powder="AM", p_m=0.5e9, T=29e-6, r_m=1e-3, R0=10e-3, R_c0=11e-3, **pulse):
    return {"geometry": {"rod_radius": r_m, "powder_radius": R0, "shell_radius": R_c0},
            "powder": {"name": powder}, "pulse": {"amplitude": p_m, "period": T, **pulse}}


def make_scene(**kw):
    from lumped.scene import scene_from_dict

    return scene_from_dict(scene_dict(**kw))


def make_fem_scene(**kw):
    """:func:`make_scene` read by the FE-aware loader (``scene.fem`` the FE's settings)."""
    from fem.settings import scene_from_dict

    return scene_from_dict(scene_dict(**kw))


def call(capsys, argv):
    """Run ``argv`` (``["fem" | "lumped" | "comparisons", ...]``) in-process; (exit code, stdout, stderr)."""
    import importlib

    cli = importlib.import_module({"fem": "fem.cli", "lumped": "lumped.cli",
                                   "comparisons": "comparisons.cli"}[argv[0]])
    try:
        code = cli.main(argv[1:])
    except SystemExit as e:
        code = e.code
    out = capsys.readouterr()
    return code, out.out, out.err


def snapshot(root):
    """Every path below ``root`` with its content (files) or None (directories, links)."""
    out = {}
    for dirpath, dirs, files in os.walk(root):
        for name in dirs + files:
            p = os.path.join(dirpath, name)
            out[p] = None if os.path.isdir(p) or os.path.islink(p) else open(p, "rb").read()
    return out
