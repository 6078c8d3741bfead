#!/usr/bin/env python3
"""House rules of docs/architecture.md, measured: source files over 700 lines, functions
over 100 lines (test modules aside) and import circles between the files of each crate.

An import is a `use` of, or an inline path to, `crate::…`, `super::…` or `self::…` that
names another file of the same crate (the longest module path that is a file); `mod x;`
declarations and the crate root (lib.rs, main.rs) do not count. Prints the findings and
exits 0 (a report, not a gate)."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MAX_FILE, MAX_FN = 700, 100


def module_of(src: Path, f: Path) -> list:
    rel = f.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "mod":
        parts = parts[:-1]
    if parts in (["lib"], ["main"]):
        return []
    return parts


def file_of(src: Path, parts: list):
    """The file of the longest prefix of `parts` that is a module file."""
    for k in range(len(parts), 0, -1):
        p = src.joinpath(*parts[:k])
        for cand in (p.with_suffix(".rs"), p / "mod.rs"):
            if cand.is_file():
                return cand
    return None


def strip_tests(text: str) -> str:
    i = text.find("#[cfg(test)]")
    return text if i < 0 else text[:i]


def imports(src: Path, f: Path, text: str) -> set:
    me = module_of(src, f)
    out = set()
    code = "\n".join(l for l in strip_tests(text).splitlines() if not l.lstrip().startswith("//"))
    # use-trees: expand `a::{b, c::{d}}` roughly by taking each path head up to `{`.
    for m in re.finditer(r"\b(crate|super|self)((?:::[A-Za-z_][A-Za-z0-9_]*)+)(::\{[^;]*)?", code):
        head, rest, tree = m.group(1), m.group(2), m.group(3)
        names = [n for n in rest.split("::") if n]
        if head == "crate":
            base = []
        elif head == "super":
            base = me[:-1]
            while names and names[0] == "super":
                names = names[1:]
                base = base[:-1]
        else:
            base = me
        paths = [base + names]
        if tree:
            for sub in re.findall(r"([A-Za-z_][A-Za-z0-9_]*)(?:::|[,}\s])", tree):
                paths.append(base + names + [sub])
        for p in paths:
            target = file_of(src, p)
            if target and target != f and target.name not in ("lib.rs", "main.rs"):
                out.add(target)
    return out


def long_functions(text: str):
    lines = strip_tests(text).splitlines()
    i = 0
    while i < len(lines):
        m = re.match(r"\s*(pub(\([a-z]+\))?\s+)?(const\s+)?(async\s+)?fn\s+(\w+)", lines[i])
        if m and not lines[i].rstrip().endswith(";"):
            depth, start, j, opened = 0, i, i, False
            while j < len(lines):
                depth += lines[j].count("{") - lines[j].count("}")
                opened = opened or "{" in lines[j]
                if opened and depth <= 0:
                    break
                j += 1
            n = j - start + 1
            if n > MAX_FN:
                yield m.group(5), start + 1, n
            i = j + 1
        else:
            i += 1


def cycles(graph: dict) -> list:
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in list(graph):
        if v not in index:
            visit(v)
    return out


def main():
    big, longs, circles = [], [], []
    for src in sorted(ROOT.glob("crates/*/src")) + [ROOT / "src"]:
        if not src.is_dir():
            continue
        graph = {}
        for f in sorted(src.rglob("*.rs")):
            text = f.read_text()
            n = text.count("\n")
            if n > MAX_FILE:
                big.append((n, f.relative_to(ROOT)))
            for name, line, length in long_functions(text):
                longs.append((length, f"{f.relative_to(ROOT)}:{line} {name}"))
            graph[f] = imports(src, f, text)
        for comp in cycles(graph):
            circles.append([str(c.relative_to(ROOT)) for c in comp])
    print(f"files over {MAX_FILE} lines: {len(big)}")
    for n, f in sorted(big, reverse=True):
        print(f"  {n:5} {f}")
    print(f"functions over {MAX_FN} lines (tests aside): {len(longs)}")
    for n, f in sorted(longs, reverse=True):
        print(f"  {n:5} {f}")
    print(f"import circles: {len(circles)}")
    for c in circles:
        print("  " + " ↔ ".join(c))


if __name__ == "__main__":
    main()
