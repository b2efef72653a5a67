#!/usr/bin/env python3
"""Shape limits of the crates' sources: file length, function length, and import circles.

    python3 tools/code_shape.py            # report and exit 1 on a breach
    python3 tools/code_shape.py --list 100 # also list functions of 100 lines or more

Limits: no file under crates/*/src over 800 lines, no function over 150 lines, no import
circle among the files (modules) of the crates named in CIRCLE_FREE. A function's length runs
from its `fn` line to its closing brace, found by counting braces outside strings, chars and
comments. A module imports another when it names `crate::other` (or `super::other` from a
direct child of the crate root) anywhere in its text; `mod.rs`-style folders count as one module.
"""

import argparse
import re
import sys
from pathlib import Path

MAX_FILE_LINES = 800
MAX_FN_LINES = 150
CIRCLE_FREE = ["planner", "dmp3"]
ROOT = Path(__file__).resolve().parent.parent

FN_RE = re.compile(r"^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?(extern\s+\"[^\"]*\"\s+)?fn\s+(\w+)")


def strip_code(text):
    """The text with strings, chars and comments blanked (newlines kept), so braces count."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append("".join(ch if ch == "\n" else " " for ch in text[i:j]))
            i = j
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r'r(#*)"', text[i:]).group(1)
            end = text.find('"' + hashes, i + len(hashes) + 2)
            end = n if end < 0 else end + 1 + len(hashes)
            out.append("".join(ch if ch == "\n" else " " for ch in text[i:end]))
            i = end
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append("".join(ch if ch == "\n" else " " for ch in text[i:j + 1]))
            i = j + 1
        elif c == "'":
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:i + 12])
            if m:
                out.append(" " * len(m.group(0)))
                i += len(m.group(0))
            else:  # a lifetime
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(path):
    """(name, first line, length) of every function with a body in the file."""
    code = strip_code(path.read_text()).split("\n")
    found = []
    for start, line in enumerate(code):
        m = FN_RE.match(line)
        if not m:
            continue
        depth, opened = 0, False
        for k in range(start, len(code)):
            for ch in code[k]:
                if ch == "{":
                    depth += 1
                    opened = True
                elif ch == "}":
                    depth -= 1
                elif ch == ";" and not opened and depth == 0:
                    break  # a declaration without a body
            else:
                if opened and depth == 0:
                    found.append((m.group(7), start + 1, k - start + 1))
                    break
                continue
            break
    return found


def module_of(src, path):
    rel = path.relative_to(src)
    parts = list(rel.parts)
    parts[-1] = parts[-1][:-3]
    if parts[-1] in ("mod", "lib", "main") and len(parts) >= 1:
        parts = parts[:-1]
    return parts[0] if parts else ""


def circles(crate):
    src = ROOT / "crates" / crate / "src"
    graph = {}
    for path in sorted(src.rglob("*.rs")):
        module = module_of(src, path)
        if not module:
            continue
        text = strip_code(path.read_text())
        targets = set(re.findall(r"\bcrate::(\w+)", text))
        if path.parent == src:
            targets |= set(re.findall(r"\bsuper::(\w+)", text))
        if "{" in text:  # `use crate::{a, b::c}` groups
            for group in re.findall(r"\bcrate::\{([^}]*)\}", text):
                targets |= set(re.findall(r"(?:^|,)\s*(\w+)", group))
        graph.setdefault(module, set()).update(t for t in targets if t != module)
    modules = set(graph)
    for m in graph:
        graph[m] &= modules
    # Tarjan's strongly connected components.
    index, low, stack, on, comps = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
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
                comps.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return comps


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--list", type=int, metavar="LINES", help="list functions of at least LINES lines")
    args = parser.parse_args()
    breaches = 0
    files = sorted((ROOT / "crates").glob("*/src/**/*.rs"))
    for path in files:
        n = path.read_text().count("\n")
        if n > MAX_FILE_LINES:
            print(f"{path.relative_to(ROOT)}: {n} lines (limit {MAX_FILE_LINES})")
            breaches += 1
    longest = []
    for path in files:
        for name, line, length in functions(path):
            longest.append((length, f"{path.relative_to(ROOT)}:{line}", name))
    longest.sort(reverse=True)
    for length, where, name in longest:
        if length > MAX_FN_LINES:
            print(f"{where}: fn {name} is {length} lines (limit {MAX_FN_LINES})")
            breaches += 1
        elif args.list and length >= args.list:
            print(f"{where}: fn {name} is {length} lines")
    for crate in CIRCLE_FREE:
        for comp in circles(crate):
            print(f"crates/{crate}: import circle among {', '.join(comp)}")
            breaches += 1
    print(f"{len(files)} files, {len(longest)} functions, {breaches} over the limits")
    return 1 if breaches else 0


if __name__ == "__main__":
    sys.exit(main())
