#!/bin/bash
# Same numbers from two travsim builds (a refactor must not change them): campaigns, models, maps and
# envelopes of summit_xl and tradr on one mixed terrain. Usage: bench/same_numbers.sh OLD_TRAVSIM NEW_TRAVSIM
# (build the old commit in a git worktree first).
set -e
W=$(mktemp -d)
OLD=${1:?old travsim}; NEW=${2:?new travsim}
$NEW terrain generate --kind mixed --size-m 14,14 --seed 5 -o $W/t.tif > /dev/null
for v in old new; do
  T=$OLD; [ $v = new ] && T=$NEW
  for r in summit_xl tradr; do
    $T campaign --robot $r --terrain $W/t.tif --trials 60 --threads 2 --seed 3 -o $W/$v/$r > /dev/null 2>&1
    $T train --data $W/$v/$r --repeats 2 --seed 1 -o $W/$v/$r.json > /dev/null 2>&1
    $T map --model $W/$v/$r.json --terrain $W/t.tif -o $W/$v/$r.tif > /dev/null 2>&1
    $T envelope --robot $r --json > $W/$v/${r}_env.json 2>/dev/null
  done
done
for r in summit_xl tradr; do
  cmp $W/old/$r/trials.csv $W/new/$r/trials.csv && echo "$r trials.csv identical ($(($(wc -l < $W/new/$r/trials.csv)-1)) trials)"
  a=$(gdalinfo -checksum $W/old/$r.tif | grep Checksum | md5sum); b=$(gdalinfo -checksum $W/new/$r.tif | grep Checksum | md5sum)
  [ "$a" = "$b" ] && echo "$r maps.tif band checksums identical"
  /usr/bin/python3 -c "
import json,sys
a=json.load(open('$W/old/${r}_env.json')); b=json.load(open('$W/new/${r}_env.json'))
keys=['ramp_up_deg','step_m','ditch_m','flat_speed_mps','turn_rate_radps']
print('$r envelope', 'identical' if all(a.get(k)==b.get(k) for k in keys) else 'DIFFERS', {k:b.get(k) for k in keys})
"
  /usr/bin/python3 -c "
import json
a=json.load(open('$W/old/$r.json'))['metrics']; b=json.load(open('$W/new/$r.json'))['metrics']
print('$r model metrics', 'identical' if a==b else 'DIFFER')
"
done
