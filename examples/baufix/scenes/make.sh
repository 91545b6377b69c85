#!/bin/sh
# Regenerates the example scenes (run from the repository root). Deterministic: same seed,
# same image and truth.
set -e
P=examples/baufix/plans
S=examples/baufix/scenes
ernest render $P/fig3-1b-structure-1.txt -o examples/baufix/scene-01.png --truth examples/baufix/scene-01.truth.json --seed 4
ernest render $P/fig3-14-structure-1.txt -o $S/fig3-14.png --truth $S/fig3-14.truth.json --seed 2
ernest render $P/fig3-18b.txt -o $S/fig3-18.png --truth $S/fig3-18.truth.json --seed 3 --loose 0
ernest render $S/fig4-4b-coloured.txt -o $S/fig4-4.png --truth $S/fig4-4.truth.json --seed 5 --difficulty medium
ernest render $P/figB-6.txt -o $S/figB-6.png --truth $S/figB-6.truth.json --seed 6 --loose 0
ernest render $P/fig3-1b-structure-1.txt $S/fig4-4b-coloured.txt -o $S/hard-two-assemblies.png --truth $S/hard-two-assemblies.truth.json --seed 7 --difficulty hard
