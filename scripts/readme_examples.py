#!/usr/bin/python3
"""Runs the commands of the README's Examples block and writes (--write) or checks (--check, the
default; ctest Readme.ExamplesMatchTheProgram) the output printed under each `$ ` line.

The commands run in a scratch folder that looks like the repository root (build/ and ../shared
linked), so they write nothing into the checkout. The check ignores timings (a number before
" s", and the progress lines a slow run prints), allows numbers 2 % or 0.15 apart (another
CPU's rounding), and a `...` line in the README stands for any lines. Exit 1 with the first difference; 77 when ../shared/data is missing outside CI.
"""
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
README = os.path.join(ROOT, "README.md")
NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
# A time and the breakdown in parentheses right after it ("0.30 s (init 0.05, stage I 0.09)").
TIMING = re.compile(r"-?\d+(?:\.\d+)? s\b(?: \([^)]*\))?")
# Progress lines (host/cli/progress.cpp) appear only when a run takes over 2 s, i.e. on a busy
# machine: they are timing, not output, and are left out of both the README and the check.
PROGRESS = re.compile(r"^nrmf \w+: \d+/\d+ \w+(?:, \d+ s, ETA \d+ s| in \d+(?:\.\d+)? s)$")
MAX_LINES = 6


def examples_block(text):
    """(start, end) line indices of the console block after '## Examples'."""
    lines = text.split("\n")
    at = lines.index("## Examples")
    start = next(i for i in range(at, len(lines)) if lines[i].startswith("```console")) + 1
    end = next(i for i in range(start, len(lines)) if lines[i].startswith("```"))
    return lines, start, end


def parse(block):
    """[(command line, [recorded output lines])] in order; blank lines separate examples."""
    items = []
    for line in block:
        if line.startswith("$ "):
            items.append((line, []))
        elif line.strip() and items:
            items[-1][1].append(line)
    return items


def run_all(items, work):
    outs = []
    for line, _ in items:
        cmd = line[2:].split("   #")[0].strip()
        p = subprocess.run(["bash", "-c", cmd], cwd=work, capture_output=True, text=True, timeout=600)
        if p.returncode != 0:
            sys.exit(f"readme_examples: `{cmd}` exited {p.returncode}: {p.stderr.strip()}")
        lines = [l for l in (p.stdout + p.stderr).splitlines()
                 if l.strip() and not l.startswith("nrmf: notice:") and not PROGRESS.match(l)]
        outs.append(lines)
    return outs


def shorten(lines):
    return lines if len(lines) <= MAX_LINES else lines[:2] + ["..."] + lines[-1:]


def same_line(want, got):
    w, g = TIMING.sub("T s", want), TIMING.sub("T s", got)
    if NUMBER.sub("#", w) != NUMBER.sub("#", g):
        return False
    for a, b in zip(NUMBER.findall(w), NUMBER.findall(g)):
        x, y = float(a), float(b)
        if abs(x - y) > max(0.15, 0.02 * max(abs(x), abs(y))):
            return False
    return True


def same(want, got):
    """The recorded lines match the real ones; '...' matches any run of lines."""
    if "..." in want:
        k = want.index("...")
        head, tail = want[:k], want[k + 1:]
        return (len(got) >= len(head) + len(tail) and same(head, got[:len(head)])
                and same(tail, got[len(got) - len(tail):] if tail else []))
    return len(want) == len(got) and all(same_line(a, b) for a, b in zip(want, got))


def main():
    write = "--write" in sys.argv[1:]
    if not os.path.isdir(os.path.join(ROOT, "..", "shared", "data")):
        print("readme_examples: ../shared/data is missing; skipped")
        return 1 if os.environ.get("CI") else 77
    text = open(README).read()
    lines, start, end = examples_block(text)
    items = parse(lines[start:end])
    with tempfile.TemporaryDirectory() as d:
        work = os.path.join(d, "repo")
        os.makedirs(work)
        os.symlink(os.path.join(ROOT, "build"), os.path.join(work, "build"))
        os.symlink(os.path.realpath(os.path.join(ROOT, "..", "shared")), os.path.join(d, "shared"))
        outs = run_all(items, work)
    if write:
        block = []
        for (line, _), out in zip(items, outs):
            block += [line] + shorten(out) + [""]
        lines[start:end] = block[:-1]
        with open(README, "w") as f:
            f.write("\n".join(lines))
        print(f"readme_examples: wrote {len(items)} examples into README.md")
        return 0
    for (line, want), got in zip(items, outs):
        if not same(want, got):
            print(f"readme_examples: the README's output of `{line[2:]}` is out of date\n  README:\n    "
                  + "\n    ".join(want) + "\n  now:\n    " + "\n    ".join(shorten(got))
                  + "\nrun scripts/readme_examples.py --write")
            return 1
    print(f"readme_examples: {len(items)} examples match")
    return 0


if __name__ == "__main__":
    sys.exit(main())
