#!/usr/bin/env python3
"""The code's shape in numbers: the longest functions and the import cycles between modules
of each crate (issue 33), and whether the analysis names the simulation.
`python3 tools/structure.py` prints them; `--check` also exits 1 when modules depend on each
other in a cycle or an analysis module (statistics, comparison, sensitivity, figures, report)
names the simulation rather than the run folders it reads (CI runs it).

A module is a file (`a/mod.rs` is `a`); module A depends on B when A's code names a path
`crate::B...` or `super::...` that resolves to B (comments and strings are skipped). An edge
between a module and one of its ancestors is not counted: a parent declares its children and
a child may use its parent's items. A name the crate root re-exports (`crate::Error`) counts as the module it
comes from; a name another module re-exports counts as that module (a parent, so not an
edge: `contact::Normal` from `contact::law` is not followed into `contact::registry`). No
module is exempt: `error` (the crate's `Error`, the sum of the stages' errors) names the stage
errors it wraps, so a stage it wraps returns its own error type and names no `crate::Error`
(the front ends' layer, `app`, converts). A cycle is a strongly connected set of two or more
modules. Standard library only.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
CRATES = [ROOT / "crates" / c / "src" for c in ("dem", "sandbag", "sandbag-cli")] + [
    ROOT / "python" / "src"
]


def strip(text):
    """The code without comments, string and char literals (each kept as empty quotes)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            out.append("\n" * text.count("\n", i, n if j < 0 else j))
            i = n if j < 0 else j + 2
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r'r(#*)"', text[i:]).group(1)
            end = '"' + hashes
            j = text.find(end, i + len(hashes) + 2)
            j = n if j < 0 else j + len(end)
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j + 1
        elif c == "'":
            m = re.match(r"'(\\.[^']*|[^'\\\n])'", text[i:])
            if m:
                out.append("''")
                i += m.end()
            else:
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def module_of(src, path):
    rel = path.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return tuple(parts)


def functions(code):
    """(name, first line, lines) of every fn with a body, by brace matching."""
    out = []
    for m in re.finditer(r"\bfn\s+(\w+)", code):
        i = m.end()
        depth_paren = 0
        while i < len(code):
            c = code[i]
            if c == "(":
                depth_paren += 1
            elif c == ")":
                depth_paren -= 1
            elif c == ";" and depth_paren == 0:
                i = -1
                break
            elif c == "{" and depth_paren == 0:
                break
            i += 1
        if i < 0 or i >= len(code):
            continue
        depth, j = 0, i
        while j < len(code):
            if code[j] == "{":
                depth += 1
            elif code[j] == "}":
                depth -= 1
                if depth == 0:
                    break
            j += 1
        first = code.count("\n", 0, m.start()) + 1
        last = code.count("\n", 0, j) + 1
        out.append((m.group(1), first, last - first + 1))
    return out


def reexports(src, mods):
    """Names the crate root re-exports (`pub use a::b::{C, D};` in lib.rs): name -> module."""
    out = {}
    for root in ("lib.rs", "main.rs"):
        f = src / root
        if not f.is_file():
            continue
        for m in re.finditer(r"pub use ([\w:]+?)(?:::\{([^}]*)\}|::(\w+));", strip(f.read_text())):
            base = m.group(1).split("::")
            names = [x.strip() for x in (m.group(2) or m.group(3)).split(",") if x.strip()]
            for k in range(len(base), 0, -1):
                if tuple(base[:k]) in mods:
                    for name in names:
                        out[name.split(" as ")[-1].strip()] = tuple(base[:k])
                    break
    return out


def resolve(mods, here, path, roots=None):
    """The longest known module that the path `a::b::c` (from `here`) lies in; a name the
    root re-exports, the module it comes from."""
    segs = path.split("::")
    if segs[0] == "crate":
        base, segs = [], segs[1:]
    elif segs[0] == "super":
        base = list(here)
        while segs and segs[0] == "super":
            base = base[:-1]
            segs = segs[1:]
    elif segs[0] == "self":
        base, segs = list(here), segs[1:]
    else:
        return None
    full = base + [s for s in segs if s and s != "{"]
    if roots and not base and full and full[0] in roots:
        return roots[full[0]]
    for k in range(len(full), -1, -1):
        if tuple(full[:k]) in mods:
            return tuple(full[:k])
    return None


def cycles(edges, nodes):
    """Tarjan's strongly connected components of two or more nodes."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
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
    for v in sorted(nodes):
        if v not in index:
            visit(v)
    return out


# The analysis reads run folders (their format's types: a scenario, a time series' samples,
# how a run ended, a heap measurement) and never the simulation: a module of the analysis
# that names one of these fails `--check`.
ANALYSIS = [("study", m) for m in ("analysis", "stats", "summary", "uncertainty", "sensitivity",
                                   "result", "report", "impact_laws", "stiffness")]
SIMULATION = ["dem", "pipeline", "app", "bench", ("setup", "bed"), ("setup", "cache"),
              ("setup", "calibration"), ("setup", "packing"), ("run", "checkpoint"),
              ("study", "queue"), ("study", "runner")]


def simulation_named(crate, here, to, code):
    """Whether analysis module `here` depends on module `to` of the simulation."""
    if crate != "sandbag" or not any(here[:len(a)] == a for a in ANALYSIS):
        return False
    return any(to[:len(x)] == (x if isinstance(x, tuple) else (x,)) for x in SIMULATION)


def main():
    check = "--check" in sys.argv
    crossings = []
    all_fns, found = [], []
    for src in CRATES:
        if not src.is_dir():
            continue
        crate = src.parent.name
        files = sorted(src.rglob("*.rs"))
        mods = {module_of(src, f): f for f in files}
        roots = reexports(src, mods)
        edges = {}
        for f in files:
            here = module_of(src, f)
            code = strip(f.read_text())
            for name, line, n in functions(code):
                all_fns.append((n, f"{f.relative_to(ROOT)}:{line}", name))
            for m in re.finditer(r"\b(?:crate|super|self)(?:::\w+)+", code):
                to = resolve(mods, here, m.group(0), roots)
                if to is None or to == here:
                    continue
                if to == here[: len(to)] or here == to[: len(here)]:
                    continue  # an ancestor or a descendant
                edges.setdefault(here, set()).add(to)
                if simulation_named(crate, here, to, code):
                    crossings.append(f"{f.relative_to(ROOT)}: {m.group(0)}")
            if crate == "sandbag" and any(here[:len(a)] == a for a in ANALYSIS):
                for m in re.finditer(r"\bdem::\w+", code):
                    crossings.append(f"{f.relative_to(ROOT)}: {m.group(0)}")
        for comp in cycles(edges, mods):
            found.append((crate, comp))
    all_fns.sort(reverse=True)
    print(f"functions: {len(all_fns)}; over 100 lines: {sum(n > 100 for n, _, _ in all_fns)}; "
          f"over 60: {sum(n > 60 for n, _, _ in all_fns)}")
    print("longest:")
    for n, where, name in all_fns[:12]:
        print(f"  {n:4d}  {name}  {where}")
    print(f"import cycles between modules: {len(found)}")
    for crate, comp in found:
        print(f"  {crate}: " + " <-> ".join("::".join(c) or "(root)" for c in comp))
    print(f"the analysis naming the simulation: {len(crossings)}")
    for c in sorted(set(crossings)):
        print(f"  {c}")
    if check and (found or crossings):
        sys.exit(1)


if __name__ == "__main__":
    main()
