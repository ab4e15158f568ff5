#!/usr/bin/env bash
# Mutation checks that show the tests bite (issue 15). Two parts, each printing caught/missed:
#
#  1. cargo-mutants over the core's atlas, evaluation, mip and color storage code
#     (core/src/atlas, eval.rs, mip.rs, mesh_colors.rs), time-boxed: MUTANTS_MINUTES (default 60)
#     of wall time, each mutant's tests limited to MUTANT_TIMEOUT seconds (default 300).
#     Results in target/mutants/mutants.out (caught.txt, missed.txt, timeout.txt); the
#     summary per file in docs/bench/mutants-core.md.
#  2. Hand-written WGSL mutations (an off-by-one in the 4D offset, the level +-1, the per-face
#     clamp removed, the diagonal rule dropped, the blend factor inverted, ...): each is
#     applied to the shader, the GPU tests run on lavapipe, and the mutation must make one
#     fail. The shader is restored after each, also when the script is stopped. The results
#     in docs/bench/mutants-wgsl.md.
#
# Usage: bash scripts/mutants.sh [wgsl|core|all|check]   (default all). Not part of the test
# command: it rebuilds and reruns the GPU tests once per mutation (about 2 minutes each here).
# `check` only verifies that every WGSL mutation's text still occurs exactly once in its
# shader (the test command runs that, so a shader change cannot leave the list stale).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
ensure_lavapipe
part="${1:-all}"
machine_line() { echo "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(nproc) cores, $(uname -sm)"; }
out=target/mutants
mkdir -p "$out"

wgsl_mutations() {
  # file | description | exact text | replacement (each text must occur exactly once)
  cat <<'EOF'
shaders/mesh_atlas.wgsl|4D offset off by one texel|    return coord.xy * inverse_power_of_two(le) + coord.zw;|    return coord.xy * inverse_power_of_two(le) + coord.zw + vec2<f32>(1.0, 0.0);
shaders/mesh_atlas.wgsl|level of detail +1|    let lod = clamp(level_of_detail(in, dworld), 0.0, top);|    let lod = clamp(level_of_detail(in, dworld) + 1.0, 0.0, top);
shaders/mesh_atlas.wgsl|level of detail -1|    let lod = clamp(level_of_detail(in, dworld), 0.0, top);|    let lod = clamp(level_of_detail(in, dworld) - 1.0, 0.0, top);
shaders/mesh_atlas.wgsl|per-face clamp removed|    return origin + q;|    return p;
shaders/mesh_atlas.wgsl|diagonal rule of the clamp dropped|        if s > r { q = q - vec2<f32>(0.5 * (s - r)); }|        if s > r { q = q; }
shaders/mesh_atlas.wgsl|trilinear blend factor inverted|            out.color = mix(c0, bilinear_at(in.coord, in.info, min(l0 + 1u, u32(top)), plane), f);|            out.color = mix(c0, bilinear_at(in.coord, in.info, min(l0 + 1u, u32(top)), plane), 1.0 - f);
shaders/mesh_atlas.wgsl|class clamp of the level dropped|    let le = min(l, k);\n    return coord.xy|    let le = l;\n    return coord.xy
shaders/mesh_atlas.wgsl|texel-centre half offset dropped|    let uv = (p + vec2<f32>(place.xy) + vec2<f32>(0.5)) * frame.atlas_size.zw;|    let uv = (p + vec2<f32>(place.xy)) * frame.atlas_size.zw;
shaders/mesh_atlas.wgsl|level's page layer ignored|    return textureSampleLevel(atlas, s_linear, uv, plane * frame.planes.y + page + place.z, 0.0);|    return textureSampleLevel(atlas, s_linear, uv, plane * frame.planes.y + page, 0.0);
shaders/mesh_atlas.wgsl|nearest rounds instead of flooring|        let texel = vec2<i32>(floor((p + vec2<f32>(0.5)) * frame.level0_size.zw * frame.level0_size.xy));|        let texel = vec2<i32>(floor(p * frame.level0_size.zw * frame.level0_size.xy));
shaders/common.wgsl|view angle left out of the level|    let cos_view = max(abs(dot(n, to_eye)) / max(dist, 1e-30), 0.125);|    let cos_view = 1.0;
shaders/common.wgsl|level-of-detail bias ignored|        return in.corner_lod - own + frame.lod.y;|        return in.corner_lod - own;
shaders/common.wgsl|face's own spacing ignored|    let own = own_spacing_weight(in.bary) * (in.log_spacing.y - in.log_spacing.x);|    let own = 0.0;
shaders/mesh_software.wgsl|software path: upper triangle of a cell dropped|    if !diagonal && s + t > 1.0 {|    if false {
shaders/mesh_software.wgsl|software path: blend factor inverted|        out.color = mix(c0, eval_linear(l0 + 1u, face, in.bary), f);|        out.color = mix(c0, eval_linear(l0 + 1u, face, in.bary), 1.0 - f);
EOF
}

check_wgsl() {
  local stale=0 n=0
  while IFS='|' read -r file what from to; do
    [ -n "$file" ] || continue
    n=$((n + 1))
    if ! python3 - "$file" "$from" <<'PY'
import sys
path, old = sys.argv[1], sys.argv[2].replace('\\n', '\n')
found = open(path).read().count(old)
sys.exit(0 if found == 1 else f"found {found} times")
PY
    then
      echo "stale WGSL mutation ($file: $what): its text is not in the shader exactly once" >&2
      stale=$((stale + 1))
    fi
  done < <(wgsl_mutations)
  [ "$stale" -eq 0 ] || exit 1
  echo "all $n WGSL mutations apply to the shaders"
}

run_wgsl() {
  local caught=0 missed=0 report="$out/wgsl.txt"
  : > "$report"
  # Build and run once unmutated: the tests must pass before a failure can mean "caught"
  # (and each mutation then rebuilds only the render crate and the tests).
  if ! cargo test -p meshcolors-tests --locked -q --test true_surface --test filtering --test seams \
       > "$out/wgsl-last.log" 2>&1; then
    echo "the GPU tests fail without a mutation: see $out/wgsl-last.log" >&2
    exit 1
  fi
  while IFS='|' read -r file what from to; do
    [ -n "$file" ] || continue
    # MUTANTS_WGSL_ONLY=TEXT: only the mutations whose description contains TEXT (a partial
    # run prints its results and leaves docs/bench/mutants-wgsl.md as it is).
    if [ -n "${MUTANTS_WGSL_ONLY:-}" ] && [[ "$what" != *"$MUTANTS_WGSL_ONLY"* ]]; then continue; fi
    cp "$file" "$out/original.wgsl"
    trap 'cp "$out/original.wgsl" "$file"' EXIT INT TERM
    python3 - "$file" "$from" "$to" <<'PY'
import sys
path, old, new = sys.argv[1], sys.argv[2].replace('\\n', '\n'), sys.argv[3].replace('\\n', '\n')
text = open(path).read()
if text.count(old) != 1:
    sys.exit(f"mutation text found {text.count(old)} times in {path}: {old!r}")
open(path, 'w').write(text.replace(old, new))
PY
    if cargo test -p meshcolors-tests --locked -q --test true_surface --test filtering --test seams \
         > "$out/wgsl-last.log" 2>&1; then
      echo "MISSED  $file: $what" | tee -a "$report"
      missed=$((missed + 1))
    else
      # Which tests failed (a shader that no longer compiles would fail them all: named so).
      local failed
      failed=$(grep -oE '^---- [^ ]+' "$out/wgsl-last.log" | cut -c6- | sed 's/^/`/; s/$/`/' | paste -sd, - | sed 's/,/, /g')
      if grep -qiE 'shader (validation|parsing) error|naga::' "$out/wgsl-last.log"; then failed="shader error: $failed"; fi
      echo "caught  $file: $what => ${failed:-build failed}" | tee -a "$report"
      caught=$((caught + 1))
    fi
    cp "$out/original.wgsl" "$file"
    trap - EXIT INT TERM
  done < <(wgsl_mutations)
  echo "WGSL mutations: $caught caught, $missed missed" | tee -a "$report"
  [ -z "${MUTANTS_WGSL_ONLY:-}" ] || return 0
  {
    echo "# WGSL mutations"
    echo
    echo "Machine: $(machine_line); $(date -u +%Y-%m-%d). Command: \`bash scripts/mutants.sh wgsl\`."
    echo
    echo "Each mutation is applied to the shader, and the GPU tests \`true_surface\`, \`filtering\` and"
    echo "\`seams\` (\`tests/tests/\`) run on lavapipe; caught means one of them failed."
    echo
    echo "| result | shader | mutation | failed tests |"
    echo "|---|---|---|---|"
    sed -E 's/^caught +([^:]+): (.*) => (.*)$/| caught | `\1` | \2 | \3 |/; s/^MISSED +([^:]+): (.*)$/| MISSED | `\1` | \2 | |/' "$report" | grep '^|'
    echo
    echo "$caught caught, $missed missed."
  } > docs/bench/mutants-wgsl.md
}

run_core() {
  if ! cargo mutants --version > /dev/null 2>&1; then
    cargo install cargo-mutants --version 27.1.0
  fi
  local minutes="${MUTANTS_MINUTES:-60}" per="${MUTANT_TIMEOUT:-300}"
  # cargo-mutants stops when the time box ends; what it finished is in its output folder.
  # In a random order (--shuffle), so that a time box that ends early still tests a sample of
  # every file rather than the first file's mutants only.
  local files=(--file 'core/src/atlas/**/*.rs' --file core/src/eval.rs --file core/src/mip.rs --file core/src/mesh_colors.rs)
  total=$(cargo mutants -p meshcolors --list "${files[@]}" | wc -l)
  echo "cargo-mutants: $total mutants in these files; testing for ${minutes} min"
  timeout "${minutes}m" cargo mutants -p meshcolors --output "$out" --timeout "$per" --jobs 1 --shuffle \
    "${files[@]}" || true
  local dir="$out/mutants.out"
  echo "cargo-mutants (core), per file: caught / missed / timeout"
  for f in $(cat "$dir"/caught.txt "$dir"/missed.txt "$dir"/timeout.txt 2>/dev/null | cut -d: -f1 | sort -u); do
    printf '  %-32s %4d / %4d / %4d\n' "$f" \
      "$(grep -c "^$f:" "$dir/caught.txt" 2>/dev/null || true)" \
      "$(grep -c "^$f:" "$dir/missed.txt" 2>/dev/null || true)" \
      "$(grep -c "^$f:" "$dir/timeout.txt" 2>/dev/null || true)"
  done
  echo "  total: $(wc -l < "$dir/caught.txt" 2>/dev/null || echo 0) caught, $(wc -l < "$dir/missed.txt" 2>/dev/null || echo 0) missed"
  {
    echo "# cargo-mutants over the core"
    echo
    echo "Machine: $(machine_line); $(date -u +%Y-%m-%d). Command: \`bash scripts/mutants.sh core\` (time box ${minutes} min, ${per} s per mutant, in a random order)."
    echo
    echo "$total mutants in these files; tested in the time box: $(cat "$dir"/caught.txt "$dir"/missed.txt "$dir"/timeout.txt "$dir"/unviable.txt 2>/dev/null | wc -l) (unviable: $(wc -l < "$dir/unviable.txt" 2>/dev/null || echo 0))."
    echo
    echo "| file | caught | missed | timeout |"
    echo "|---|---|---|---|"
    for f in $(cat "$dir"/caught.txt "$dir"/missed.txt "$dir"/timeout.txt 2>/dev/null | cut -d: -f1 | sort -u); do
      echo "| \`$f\` | $(grep -c "^$f:" "$dir/caught.txt" 2>/dev/null || true) | $(grep -c "^$f:" "$dir/missed.txt" 2>/dev/null || true) | $(grep -c "^$f:" "$dir/timeout.txt" 2>/dev/null || true) |"
    done
    echo
    echo "Missed mutants:"
    echo
    sed 's/^/- /' "$dir/missed.txt" 2>/dev/null || true
  } > docs/bench/mutants-core.md
}

case "$part" in
  wgsl) run_wgsl ;;
  core) run_core ;;
  all) run_wgsl; run_core ;;
  check) check_wgsl ;;
  *) echo "usage: $0 [wgsl|core|all|check]" >&2; exit 2 ;;
esac
