#!/usr/bin/env bash
# Golden vectors for tests/dnf/test_fcl_reference.cpp, produced with the
# authors' FCL implementation (https://github.com/glasgowneuro/feedforward_closedloop_learning,
# GPL-3; a test partner like scipy: none of its code is in dnfkit).
#
#   generate_fcl.sh GIT_DIR [OUT]
#
# GIT_DIR: a clone (bare or not) of that repository holding the two commits
# below; OUT: default fcl.json beside this script. Each commit is exported
# with `git archive` into a scratch folder, built with g++ together with
# fcl_reference_driver.cpp (dnfkit's driver: it only calls the reference's
# public API) and run; python3 merges the two outputs. The test reads only
# the committed JSON.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
git_dir=${1:?usage: generate_fcl.sh GIT_DIR [OUT]}
out=${2:-$here/fcl.json}
# The thesis form: error injected at the first layer, divided by each
# neuron's mean |w| on the way forward (the last commit with it, 2022-01-31).
mean_weight=64455e9a160b443997f6b99e462199f73935eaf0
# The published form today: multiplied by the previous layer's size.
previous_layer=3dad98ade2b679830c3e16ee6609ed705f1dda38
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
build() {  # commit name extra-flags
  mkdir -p "$work/$2"
  git --git-dir="$git_dir" archive "$1" | tar -x -C "$work/$2"
  local src=$work/$2
  # -ffp-contract=off: plain multiply-adds, as the reference is usually built.
  g++ -std=c++17 -O2 -DNDEBUG -ffp-contract=off $3 -w -I"$src" -I"$src/fcl" "$here/fcl_reference_driver.cpp" \
    "$src/fcl.cpp" "$src/fcl/neuron.cpp" "$src/fcl/layer.cpp" "$src/fcl/bandpass.cpp" -o "$work/$2/driver" -lpthread
  "$work/$2/driver" "$1" > "$work/$2.json"
}
build "$mean_weight" mean_weight ""
build "$previous_layer" previous_layer -DFCL_API_2022
python3 - "$work/mean_weight.json" "$work/previous_layer.json" "$out" "$git_dir" "$mean_weight" "$previous_layer" <<'PY'
import json, subprocess, sys
mean, prev, out, git_dir, c_mean, c_prev = sys.argv[1:]
def date(c):
    return subprocess.check_output(["git", "--git-dir", git_dir, "show", "-s", "--format=%cI", c], text=True).strip()
m, p = json.load(open(mean)), json.load(open(prev))
assert m["resonators"] == p["resonators"], "the filter code is the same in both commits"
doc = {
    "reference": "https://github.com/glasgowneuro/feedforward_closedloop_learning",
    "generator": "tests/reference/generate_fcl.sh (driver: tests/reference/fcl_reference_driver.cpp)",
    "forms": [
        {"normalisation": "mean_weight", "commit": c_mean, "commit_date": date(c_mean), "cases": m["cases"]},
        {"normalisation": "previous_layer", "commit": c_prev, "commit_date": date(c_prev), "cases": p["cases"]},
    ],
    "resonators_commit": c_prev,
    "resonators": p["resonators"],
}
with open(out, "w") as f:
    json.dump(doc, f, separators=(",", ":"))
    f.write("\n")
print("wrote", out)
PY
