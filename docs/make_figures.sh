#!/bin/sh
# Regenerates every figure of docs/results.md (from the repository root): the paper's Figs. 1-6
# (lumped model, about 10 s) and the default scene's FE run rendered (about a minute).
# docs/figures holds the marker of a 'lumped figures' result (.pulsecompact-result), so that the
# figures may be written into it again (docs/guarantees.md: every --out).
set -e
python -m lumped figures --out docs/figures --quiet
out=$(mktemp -d)
python -m fem run scenes/default.toml --out "$out/default"
python -m fem render "$out/default" --out docs/figures/default_scene.png --times 0,10,20,end --window 1200,520
python -m fem render "$out/default" --out docs/figures/default_scene_rho_unloaded.png --field rho_unloaded \
    --times 10,20,40,end --window 1200,520
rm -rf "$out"
# the validity atlas's maps and collapse, drawn from the shipped data alone (nothing runs; ~40 s)
python -m comparisons atlas --report-only --out docs/figures/atlas
# each cause's bound against the measured part on points it never saw (shipped data alone, ~3 s)
python benchmarks/bounds.py --figure docs/figures/atlas/bounds_unseen.png
# the uniformity part's swings with the period: redrawn from benchmarks/data/swings.csv (to run the
# scan again, about a minute: python benchmarks/swings.py --check 110,128,150)
python benchmarks/swings.py --plot-only
# CLAIMS=1: also the paper's figures redrawn with the FE by `comparisons claims` (the whole audit,
# about 10 minutes on 2 cores; its store, data and report stay in out/claims)
if [ -n "$CLAIMS" ]; then
    python -m comparisons claims --out out/claims --workers 2 --quiet
    cp out/claims/claims_fig*.png docs/figures/
fi
# REAL_PULSES=1: also the split by cause against the decrement (benchmarks/real_pulses.py: 18
# splits, about 20 minutes on a loaded 2-core machine; its table in out/real_pulses)
if [ -n "$REAL_PULSES" ]; then
    python benchmarks/real_pulses.py --out out/real_pulses --plot docs/figures/real_pulses.png
fi
