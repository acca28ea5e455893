#!/bin/bash
# --help in CPU s: eager (BASE's cli/app.py, cli/main.py) vs lazy (HEAD), alternated, each without and with the package's bytecode
cd "$(dirname "$0")/.."
BASE="${1:-3e8aa62}"  # the commit before the lazy commands
m() { for i in 1 2 3 4 5 6; do env time -f "%U %S" .venv/bin/mitsuba-ir --help > /dev/null; done 2>&1 | awk '{s+=$1+$2} END {printf "%.3f", s/NR}'; }
nopyc() { find mitsuba_ir -name __pycache__ -exec rm -rf {} +; rm -rf __pycache__; }
pyc() { .venv/bin/python -m compileall -q mitsuba_ir mitsuba_ir_launch.py > /dev/null; }
for round in 1 2; do
  git show $BASE:mitsuba_ir/cli/app.py > mitsuba_ir/cli/app.py; git show $BASE:mitsuba_ir/cli/main.py > mitsuba_ir/cli/main.py
  nopyc; a=$(m); pyc; b=$(m)
  git checkout -q HEAD -- mitsuba_ir/cli/app.py mitsuba_ir/cli/main.py
  nopyc; c=$(m); pyc; d=$(m)
  echo "round $round: eager no-pyc $a, eager pyc $b, lazy no-pyc $c, lazy pyc $d"
done
git status --short mitsuba_ir/cli
