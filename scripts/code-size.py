#!/usr/bin/env python3
"""The largest Rust files and functions of the workspace at a git revision (default: the
working tree), for the structure's before/after figures.

    python3 scripts/code-size.py [REV] [--top N] [--all]

Without --all, tests, examples and benchmarks' test files are left out (a test's length is
its scenario's). Function length counts the lines from `fn` to its closing brace, matching
braces outside strings and comments well enough for this codebase.
"""
import re
import subprocess
import sys


def files_at(rev):
    if rev is None:
        out = subprocess.check_output(["git", "ls-files", "*.rs"]).decode()
        return [(f, open(f, encoding="utf-8").read()) for f in out.split()]
    out = subprocess.check_output(["git", "ls-tree", "-r", "--name-only", rev]).decode()
    names = [f for f in out.split() if f.endswith(".rs")]
    return [(f, subprocess.check_output(["git", "show", f"{rev}:{f}"]).decode("utf-8", "replace")) for f in names]


FN = re.compile(r"\s*(pub(\([a-z:]+\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+(\w+)")


def code_of(line):
    """The line without string literals and a trailing // comment (for brace counting)."""
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])'", "''", line)
    return line.split("//", 1)[0]


def functions(text):
    lines = text.split("\n")
    found = []
    for i, line in enumerate(lines):
        m = FN.match(line)
        if not m:
            continue
        depth, opened = 0, False
        for j in range(i, len(lines)):
            code = code_of(lines[j])
            if not opened and code.rstrip().endswith(";") and "{" not in code:
                break
            for ch in code:
                if ch == "{":
                    depth += 1
                    opened = True
                elif ch == "}":
                    depth -= 1
            if opened and depth == 0:
                found.append((j - i + 1, i + 1, m.group(6)))
                break
    return found


def main():
    args = sys.argv[1:]
    top = 12
    include_all = "--all" in args
    if "--top" in args:
        top = int(args[args.index("--top") + 1])
        del args[args.index("--top") : args.index("--top") + 2]
    args = [a for a in args if a != "--all"]
    rev = args[0] if args else None
    entries = files_at(rev)
    if not include_all:
        entries = [(f, t) for f, t in entries if not re.search(r"(^|/)(tests|examples|benches)/", f)]
    sizes = sorted(((t.count("\n"), f) for f, t in entries), reverse=True)
    fns = sorted(((n, f, line, name) for f, t in entries for n, line, name in functions(t)), reverse=True)
    label = rev or "working tree"
    print(f"## {label}: largest files (lines)")
    for n, f in sizes[:top]:
        print(f"{n:6} {f}")
    print(f"\n## {label}: longest functions (lines)")
    for n, f, line, name in fns[:top]:
        print(f"{n:6} {name} ({f}:{line})")
    over = sum(1 for n, *_ in fns if n > 80)
    print(f"\nfunctions over 80 lines: {over}; files over 600 lines: {sum(1 for n, _ in sizes if n > 600)}")


main()
