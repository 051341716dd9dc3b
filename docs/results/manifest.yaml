# The results files the documentation's pages read, and the command that writes each
# (run from the repository's root with the package installed; `S=satrise-drake`).
# A folder's entry holds for every file in it; the longest matching entry wins.
# docs/_ext/results.py reads this file; tests/test_docs_results.py checks that every
# results file a page uses has an entry.
paper: satrise-drake simulate --out docs/results/paper
animation: satrise-drake simulate --out out/paper --html out/paper/arm.html && satrise-drake screenshot out/paper/arm.html --out docs/results/animation/arm.png --at 0.8
compare: satrise-drake compare --out docs/results/compare
compare-sharp-friction: satrise-drake compare --scenario paper-experiment-sharp-friction --out docs/results/compare-sharp-friction
compare-hardware: satrise-drake compare --scenario paper-experiment-hardware --out docs/results/compare-hardware
hardware-effects: satrise-drake robustness --cases docs/results/hardware-effects.cases.yaml --out docs/results/hardware-effects
robustness: satrise-drake robustness --out docs/results/robustness
margins/paper-experiment/saturated-rise: satrise-drake margins --out docs/results/margins/paper-experiment/saturated-rise
margins/paper-experiment/saturated-rise-at-control: satrise-drake margins --break-at control --out docs/results/margins/paper-experiment/saturated-rise-at-control
margins/paper-experiment/saturated-rise-at-control-without-friction: satrise-drake margins --break-at control --without-friction --out docs/results/margins/paper-experiment/saturated-rise-at-control-without-friction
margins/paper-experiment/pid-antiwindup: satrise-drake margins --controller pid-antiwindup --out docs/results/margins/paper-experiment/pid-antiwindup
margins/paper-experiment/adaptive-bounded: satrise-drake margins --controller adaptive-bounded --out docs/results/margins/paper-experiment/adaptive-bounded
margins/paper-experiment-sharp-friction/saturated-rise: satrise-drake margins --scenario paper-experiment-sharp-friction --out docs/results/margins/paper-experiment-sharp-friction/saturated-rise
margins/paper-experiment-sharp-friction/pid-antiwindup: satrise-drake margins --scenario paper-experiment-sharp-friction --controller pid-antiwindup --out docs/results/margins/paper-experiment-sharp-friction/pid-antiwindup
margins/paper-experiment-sharp-friction/adaptive-bounded: satrise-drake margins --scenario paper-experiment-sharp-friction --controller adaptive-bounded --out docs/results/margins/paper-experiment-sharp-friction/adaptive-bounded
margins/paper-experiment-hardware/saturated-rise: satrise-drake margins --scenario paper-experiment-hardware --out docs/results/margins/paper-experiment-hardware/saturated-rise
margins/paper-experiment-hardware/pid-antiwindup: satrise-drake margins --scenario paper-experiment-hardware --controller pid-antiwindup --out docs/results/margins/paper-experiment-hardware/pid-antiwindup
margins/paper-experiment-hardware/adaptive-bounded: satrise-drake margins --scenario paper-experiment-hardware --controller adaptive-bounded --out docs/results/margins/paper-experiment-hardware/adaptive-bounded
sweep: satrise-drake sweep --config examples/sweeps/paper-monte-carlo.yaml --out docs/results/sweep --workers 2
region/saturated-rise: satrise-drake region --controller saturated-rise --out docs/results/region/saturated-rise
region/pid-antiwindup: satrise-drake region --controller pid-antiwindup --out docs/results/region/pid-antiwindup
region/adaptive-bounded: satrise-drake region --controller adaptive-bounded --out docs/results/region/adaptive-bounded
tune/pid-antiwindup: satrise-drake tune --controller pid-antiwindup --out docs/results/tune/pid-antiwindup
tune/adaptive-bounded: satrise-drake tune --controller adaptive-bounded --out docs/results/tune/adaptive-bounded
bench/settings.md: python -m satrise_drake.bench.settings --out docs/results/bench
bench: python -m satrise_drake.bench --out docs/results/bench
bench/results-4fbc3e2.json: python -m satrise_drake.bench, run at commit 4fbc3e2 (before the loop was made fast; kept for comparison)
own-arm/published_arm.urdf: satrise-drake urdf --p 3.473 0.196 0.242 --out docs/results/own-arm/published_arm.urdf
own-arm/run: satrise-drake simulate --scenario docs/results/own-arm/published-arm.yaml --out docs/results/own-arm/run
screenshots/notebook.png: sphinx-build -W -b html docs docs/_build/html && satrise-drake screenshot docs/_build/html/notebooks/own_diagram.html --out docs/results/screenshots/notebook.png --at 5 --size 1100x5600
screenshots/api-systems.png: sphinx-build -W -b html docs docs/_build/html && satrise-drake screenshot docs/_build/html/api/systems.html --out docs/results/screenshots/api-systems.png --at 1 --size 1100x2400
zoo: satrise-drake zoo --out docs/results/zoo
your-robot/panda-design: satrise-drake design --scenario panda --out docs/results/your-robot/panda-design
your-robot/ur5-design: satrise-drake design --scenario ur5 --out docs/results/your-robot/ur5-design
your-robot/paper-design: satrise-drake design --scenario paper-experiment --out docs/results/your-robot/paper-design
your-robot/panda-run: satrise-drake simulate --scenario panda --out docs/results/your-robot/panda-run
your-robot/ur5-run: satrise-drake simulate --scenario ur5 --out docs/results/your-robot/ur5-run
your-robot/panda-compare: satrise-drake compare --scenario panda --out docs/results/your-robot/panda-compare
your-robot/ur5-compare: satrise-drake compare --scenario ur5 --out docs/results/your-robot/ur5-compare
your-robot/panda-margins: satrise-drake margins --scenario panda --break-at control --points 4 --out docs/results/your-robot/panda-margins
your-robot/ur5-margins: satrise-drake margins --scenario ur5 --break-at control --points 4 --out docs/results/your-robot/ur5-margins
your-robot/panda.png: satrise-drake simulate --scenario panda --set control_period_s=0.001 --duration 4 --steady-from 2 --out out/panda --html out/panda/arm.html && satrise-drake screenshot out/panda/arm.html --out docs/results/your-robot/panda.png --at 3 --timeout 600
lab/paper-hardware: satrise-drake drive --with-robot --scenario paper-experiment-hardware --out docs/results/lab/paper-hardware (on an idle machine)
lab/paper-hardware-lockstep: satrise-drake drive --lockstep --scenario paper-experiment-hardware --out docs/results/lab/paper-hardware-lockstep
lab/panda: satrise-drake drive --with-robot --scenario panda --period 0.001 --out docs/results/lab/panda (on an idle machine)
lab/panda-lockstep: satrise-drake drive --lockstep --scenario panda --period 0.001 --out docs/results/lab/panda-lockstep
lab/panda-simulated: satrise-drake simulate --scenario panda --set control_period_s=0.001 --out docs/results/lab/panda-simulated
lab/paper-hardware-simulated: satrise-drake simulate --scenario paper-experiment-hardware --out docs/results/lab/paper-hardware-simulated
