#!/usr/bin/env bash
# Ships a training run as skills/<name>: the newest checkpoint's weights, normalisers and
# manifest (no optimiser states), the reference motion it trained on and its reward curve,
# with an evaluation of 20 episodes from random phases on the fine simulation stored in the
# manifest; a run whose joints leave the range policy_runner accepts is refused. An existing
# skill of that name is replaced by rename-aside, never deleted first.
# Usage: scripts/ship-skill.sh RUN_DIR NAME [EVAL_SECONDS]   (WIA=path/to/wia to choose the binary)
set -euo pipefail
run=${1:?run directory}
name=${2:?skill name}
seconds=${3:-10}
cd "$(dirname "$0")/.."
wia=${WIA:-${CARGO_TARGET_DIR:-target}/release/wia}
ck="$run/checkpoints/$(cat "$run/latest")"
ref=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["reference"])' "$ck/manifest.json")
# A relative path is relative to where training started: usually the run directory's parent.
for base in "" "$(dirname "$run")/" "$run/"; do
  [[ -f "$base$ref" ]] && { ref="$base$ref"; break; }
done
[[ -f "$ref" ]] || { echo "ship-skill: the run's reference motion is not found: $ref" >&2; exit 1; }
dest="skills/$name"
tmp="skills/.$name.part"
rm -rf "$tmp"
mkdir -p "$tmp"
cp "$ck"/policy.bpk "$ck"/discriminator.bpk "$ck"/state.json "$ck"/manifest.json "$tmp"/
cp "$ref" "$tmp/reference.ref.json"
cp "$run/reward_curve.png" "$tmp/"
python3 - "$tmp/manifest.json" "$dest/reference.ref.json" "$name" <<'PY'
import json, sys
path, ref, name = sys.argv[1:]
m = json.load(open(path))
m["reference"], m["name"] = ref, name
json.dump(m, open(path, "w"), indent=2)
PY
"$wia" eval "$tmp" --reference "$tmp/reference.ref.json" --episodes 20 --seconds "$seconds" \
  --random-phases --fine --save
# A skill whose joints leave the range policy_runner accepts would stop being controlled.
python3 - "$tmp/manifest.json" <<'PY' || { rm -rf "$tmp"; exit 1; }
import json, sys
e = json.load(open(sys.argv[1]))["eval"]
if e.get("range_exits", 0) > 0:
    sys.exit(f"ship-skill: {e['range_exits']} of {e['episodes']} episodes take a joint past the range policy_runner accepts; not shipped")
PY
if [[ -e "$dest" ]]; then
  rm -rf "skills/.$name.old"
  mv "$dest" "skills/.$name.old"
fi
mv "$tmp" "$dest"
rm -rf "skills/.$name.old"
echo "shipped $dest"
