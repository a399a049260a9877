#!/usr/bin/env bash
# The bake command end to end on the Cornell Box: a tiny bake writes the default file with a
# summary; a rerun reuses it; other parameters, a damaged and a truncated file are rebaked
# with the reason; Ctrl-C writes nothing; bad input exits 2 with a clear message. The same for a
# patch store (--store).
# usage: bake.sh <bake executable> <output folder>
set -euo pipefail
exe=$(realpath "$1") out=$2
rm -rf "$out"; mkdir -p "$out"; cd "$out"
fail() { echo "FAIL: $*"; exit 1; }
file=bake/cornell-box.bounce-bake
tiny=(--patches 200 --rays 128)

# 1. A fresh bake: summary and file.
"$exe" "${tiny[@]}" > log1.txt 2> err1.txt || fail "first bake exited $?: $(cat err1.txt)"
cat log1.txt
grep -q "^$file: not found, baking$" log1.txt || fail "no 'not found, baking' line"
for line in "^scene " "^patches " "^render mesh " "^form factors " "^row sums " "^reciprocity " "^matrix " \
            "^stages " "^wrote $file "; do
  grep -q "$line" log1.txt || fail "summary lacks '$line'"
done
patches=$(sed -nE 's/^patches +([0-9]+) .*/\1/p' log1.txt)
[ "$patches" -ge 120 ] && [ "$patches" -le 300 ] || fail "$patches patches for a target of 200"
grep -qE "^stages .*patches [0-9.]+ s, form factors [0-9.]+ s, transport [0-9.]+ s, compression [0-9.]+ s" log1.txt \
  || fail "stage times missing"
grep -qE "stored block16 .*[0-9.]+x smaller" log1.txt || fail "no matrix size ratio"
grep -q "form factors: " err1.txt || fail "no progress lines on stderr: $(cat err1.txt)"
[ "$(head -c 8 $file)" = BOUNCEBK ] || fail "$file does not start with the magic"
cp $file first.bounce-bake

# 2. The same scene and parameters: reused, the file untouched.
"$exe" "${tiny[@]}" > log2.txt 2>&1 || fail "rerun exited $?"
grep -q "^$file: reused" log2.txt || fail "rerun did not reuse: $(cat log2.txt)"
grep -q "^wrote" log2.txt && fail "rerun wrote the file again"
cmp -s $file first.bounce-bake || fail "rerun changed the file"
grep -q "^row sums " log2.txt || fail "no summary for a reused bake"

# 3. Other parameters: stale, with what differs.
cp first.bounce-bake other.bounce-bake
"$exe" --patches 200 --rays 64 --out other.bounce-bake > log3.txt 2>&1 || fail "stale rebake exited $?"
grep -q "^other.bounce-bake: stale (made for 128 rays per patch, 64 asked), rebaking$" log3.txt \
  || fail "no stale message: $(cat log3.txt)"
grep -q "^wrote other.bounce-bake" log3.txt || fail "stale file not rebaked"
"$exe" --patches 200 --rays 64 --drop-budget 0.01 --out other.bounce-bake > log3b.txt 2>&1 || fail "drop-budget rebake exited $?"
grep -q "^other.bounce-bake: stale (made for drop budget 0, 0.00999999978 asked), rebaking$" log3b.txt \
  || fail "no drop-budget stale message: $(cat log3b.txt)"
"$exe" --patches 200 --rays 64 --drop-budget 0.01 --first-bounce separate --out other.bounce-bake > log3c.txt 2>&1 \
  || fail "first-bounce rebake exited $?"
grep -q "^other.bounce-bake: stale (made for first bounce auto, separate asked), rebaking$" log3c.txt \
  || fail "no first-bounce stale message: $(cat log3c.txt)"
grep -q "first bounce gathered over sender samples" log3c.txt || fail "no first-bounce line: $(cat log3c.txt)"
grep -q "^sender samples [0-9]* non-zeros over 8 samples per patch" log3c.txt || fail "no sender line: $(cat log3c.txt)"
"$exe" --patches 200 --rays 64 --drop-budget 0.01 --first-bounce separate --sender-samples off --out other.bounce-bake \
  > log3d.txt 2>&1 || fail "sender-samples rebake exited $?"
grep -q "^other.bounce-bake: stale (made for sender samples on, off asked), rebaking$" log3d.txt \
  || fail "no sender-samples stale message: $(cat log3d.txt)"
grep -q "first bounce gathered from F's non-zeros" log3d.txt || fail "no patch-level first bounce: $(cat log3d.txt)"

# 4. A damaged byte in the payload: corrupt (checksum), rebaked; then reused again.
size=$(stat -c %s $file)
printf '\xa5' | dd of=$file bs=1 seek=$((size / 2)) conv=notrunc status=none
"$exe" "${tiny[@]}" > log4.txt 2>&1 || fail "corrupt rebake exited $?"
grep -q "^$file: corrupt (payload checksum mismatch.*), rebaking$" log4.txt || fail "no corrupt message: $(cat log4.txt)"
grep -q "^wrote $file" log4.txt || fail "corrupt file not rebaked"
"$exe" "${tiny[@]}" > log5.txt 2>&1 || fail "rerun after rebake exited $?"
grep -q "^$file: reused" log5.txt || fail "the rebaked file is not reused"

# 5. Truncated inside the header.
truncate -s 50 $file
"$exe" "${tiny[@]}" > log6.txt 2>&1 || fail "truncated rebake exited $?"
grep -q "^$file: corrupt (truncated inside the header (50 of 88 bytes)), rebaking$" log6.txt \
  || fail "no truncation message: $(cat log6.txt)"
[ "$(stat -c %s $file)" -gt 88 ] || fail "truncated file not rebaked"

# 6. --force bakes a valid file again.
"$exe" "${tiny[@]}" --force > log7.txt 2>&1 || fail "--force exited $?"
grep -q "^$file: --force, baking$" log7.txt && grep -q "^wrote $file" log7.txt || fail "--force did not bake"

# 7. Ctrl-C while baking: exit 130, nothing written.
expect_interrupted() {  # expect_interrupted <file> <what: bake|store> args...
  local file=$1 what=$2; shift 2
  "$exe" "$@" > int.txt 2> int_err.txt &
  local pid=$!
  for _ in $(seq 1 300); do grep -q "%" int_err.txt 2>/dev/null && break; sleep 0.1; done
  kill -INT $pid
  local rc=0; wait $pid || rc=$?
  [ $rc -eq 130 ] || fail "interrupted $what exited $rc, not 130: $(cat int_err.txt)"
  grep -q "^interrupted: no $what written (an existing file is untouched)$" int_err.txt || fail "no $what interrupt message"
  [ ! -e "$file" ] && [ ! -e "$file.tmp" ] || fail "an interrupted $what left a file"
}
expect_interrupted interrupted.bounce-bake bake --patches 3000 --rays 4096 --out interrupted.bounce-bake

# 8. Bad input: exit code 2 and one clear line.
expect_bad() {  # expect_bad "<message regex>" args...
  local want=$1; shift
  local rc=0; "$exe" "$@" > bad.txt 2>&1 || rc=$?
  [ $rc -eq 2 ] || fail "'$*' exited $rc, not 2: $(cat bad.txt)"
  grep -qE "^bake: error: $want" bad.txt || fail "'$*' said: $(cat bad.txt)"
}
expect_bad "unknown option --frobnicate" --frobnicate
expect_bad "--rays 5: expected a number in 16\.\.1048576" --rays 5
expect_bad "--patches 12x: expected a number" --patches 12x
expect_bad "--bounces 17: expected a number in 1\.\.16" --bounces 17
expect_bad "--compression zip: use block16, block8 or none" --compression zip
expect_bad "--patch-size -1: expected a size > 0" --patch-size -1
expect_bad "--drop-budget 0\.5: expected a fraction of a receiver's light in 0\.\.0\.05" --drop-budget 0.5
expect_bad "--drop-budget nan: expected a fraction" --drop-budget nan
expect_bad "--first-bounce: first bounce 'both': expected auto, separate or in-matrix" --first-bounce both
expect_bad "--sender-samples: 'yes' is not on or off" --sender-samples yes
expect_bad "--patches and --patch-size" --patches 100 --patch-size 0.5
expect_bad "--out: missing value" --out
expect_bad "no-such-scene\.gltf: no such scene file" --scene no-such-scene.gltf
expect_bad "--bounces does not apply to --store" --store x.bounce-store --bounces 3
expect_bad "--compression does not apply to --store" --store x.bounce-store --compression none
expect_bad "--store and --out: a patch store or a bake file, not both" --store x.bounce-store --out y.bounce-bake
expect_bad "--store: missing value" --store
[ ! -e x.bounce-store ] || fail "a refused --store wrote a file"
"$exe" --help | grep -q "^usage: bake" || fail "--help"
"$exe" --help | grep -q "^  --store FILE " || fail "--help lacks --store"

# 9. The patch store: a fresh one with its summary, kept when valid, rebaked when stale,
# damaged or truncated, --force, Ctrl-C.
store=stores/cornell.bounce-store
small=(--patches 600 --rays 128 --store $store)
"$exe" "${small[@]}" > s1.txt 2> s1err.txt || fail "store bake exited $?: $(cat s1err.txt)"
cat s1.txt
grep -q "^$store: not found, baking$" s1.txt || fail "no 'not found, baking' line for the store"
for line in "^patches " "^render mesh " "^form factors +[0-9]+ non-zeros" "^sender samples [0-9]+ non-zeros" \
            "^row sums " "^chunks +[0-9]+ of 256 patches" "^store +[0-9]+ bytes" "^wrote $store "; do
  grep -qE "$line" s1.txt || fail "store summary lacks '$line'"
done
grep -qE "^stages +patches [0-9.]+ s, form factors [0-9.]+ s, write [0-9.]+ s, total" s1.txt || fail "store stage times"
grep -q "form factors: " s1err.txt || fail "no store progress on stderr"
[ "$(head -c 8 $store)" = BOUNCEST ] || fail "$store does not start with the magic"
bytes=$(sed -nE 's/^store +([0-9]+) bytes.*/\1/p' s1.txt)
[ "$bytes" -eq "$(stat -c %s $store)" ] || fail "the summary's bytes are not the file's"
cp $store first.bounce-store
"$exe" "${small[@]}" > s2.txt 2>&1 || fail "store rerun exited $?"
grep -q "^$store: valid, a patch store for this scene and these parameters" s2.txt || fail "store not kept: $(cat s2.txt)"
grep -q "^wrote" s2.txt && fail "a valid store was written again"
cmp -s $store first.bounce-store || fail "the store rerun changed the file"
"$exe" --patches 600 --rays 64 --store $store > s3.txt 2>&1 || fail "stale store exited $?"
grep -q "^$store: stale (made for 128 rays per patch, 64 asked), rebaking$" s3.txt || fail "no stale store line: $(cat s3.txt)"
cp first.bounce-store $store
size=$(stat -c %s $store)
printf '\x5a' | dd of=$store bs=1 seek=$((size / 2)) conv=notrunc status=none
"$exe" "${small[@]}" > s4.txt 2>&1 || fail "damaged store exited $?"
grep -qE "^$store: corrupt \($store: chunk [0-9]+ \(patches [0-9]+\.\.[0-9]+\): checksum mismatch.*\), rebaking$" s4.txt \
  || fail "no damaged-chunk line: $(cat s4.txt)"
cmp -s $store first.bounce-store || fail "the rebaked store differs from the first"
truncate -s 1000 $store
"$exe" "${small[@]}" > s5.txt 2>&1 || fail "truncated store exited $?"
grep -qE "^$store: corrupt \(truncated \(1000 of [0-9]+ bytes\)\), rebaking$" s5.txt || fail "no truncation line: $(cat s5.txt)"
"$exe" "${small[@]}" --force > s6.txt 2>&1 || fail "store --force exited $?"
grep -q "^$store: --force, baking$" s6.txt && grep -q "^wrote $store" s6.txt || fail "--force did not rebake the store"
expect_interrupted interrupted.bounce-store store --patches 20000 --rays 4096 --store interrupted.bounce-store
echo "bake app ok"
