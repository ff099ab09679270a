"""No circular calls between the C files of firmware/ and hostio/ (the host build and,
when built, the Cortex-M images): every file of build/compile_commands.json under those
folders has its gcc -fcallgraph-info dump (the host build writes <object>.ci beside each
object, root CMakeLists.txt; a unit built without it, or through a launcher such as
ccache, which does not store .ci files, is compiled again with it into a scratch folder), the calls between files
are read from the .ci files, and any circle (a file that reaches itself) is printed. Calls to the contracts an upper layer implements for a lower one (satmd/port.h,
canode_port_send / canode_port_config, the board's port_cm_* upcalls) are the designed
way up and are left out. tests/python/test_target.py reads the Cortex-M images' graphs
with this file's file_calls.

    python3 tests/target/call_cycles.py [BUILD]     exit 0: none, 1: circles (listed)
"""
import concurrent.futures
import json
import pathlib
import re
import shlex
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"([^}]*)\}')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def contract_names():
    names = {"canode_port_send", "canode_port_config"}
    port_h = (ROOT / "firmware/app/include/satmd/port.h").read_text()
    names |= set(re.findall(r"^\w[\w\s\*]*?\b(port_\w+)\(", port_h, re.M))
    names |= set(re.findall(r"\b(port_cm_\w+)\(", (ROOT / "firmware/port/cortexm/board.h").read_text()))
    return names


def built_dump(args, directory):
    """the .ci file the build wrote beside this unit's object, or None: not asked for, or
    missing or older than the object (made through a compiler launcher such as ccache: a hit
    restores the object only; compile_commands.json does not name the launcher)"""
    if "-fcallgraph-info" not in args:
        return None
    obj = pathlib.Path(directory) / args[args.index("-o") + 1]
    ci = obj.with_suffix(".ci")
    try:
        # cc1 writes the .ci just before the assembler writes the object
        return ci if ci.stat().st_mtime >= obj.stat().st_mtime - 30 else None
    except OSError:
        return None


def callgraph(build, scratch):
    """the -fcallgraph-info dump of each firmware/hostio C file of the host build: the
    build's own, or compiled again with it"""
    units = json.loads((build / "compile_commands.json").read_text())
    seen, jobs, dumps = set(), [], []
    for k, u in enumerate(units):
        src = pathlib.Path(u["file"]).resolve()
        rel = src.relative_to(ROOT) if ROOT in src.parents else None
        if rel is None or rel.suffix != ".c" or rel.parts[0] not in ("firmware", "hostio") or rel in seen:
            continue
        seen.add(rel)
        args = shlex.split(u["command"]) if "command" in u else u["arguments"]
        ci = built_dump(args, u["directory"])
        if ci is not None:
            dumps.append(ci)
            continue
        out = scratch / f"u{k}.o"
        i = args.index("-o")
        args = args[:i] + ["-o", str(out)] + args[i + 2:]
        args = args + ["-fcallgraph-info", "-Wno-error"]
        jobs.append((args, u["directory"]))
        dumps.append(out.with_suffix(".ci"))
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        list(pool.map(lambda j: subprocess.run(j[0], cwd=j[1], check=True, capture_output=True),
                      jobs))
    return dumps


def file_calls(dumps):
    """file -> files it calls; a caller and the callees its own unit defines (a static
    function, or main, may have the same name in several files) are that unit's file, any
    other callee the file defining it"""
    units, defined = [], {}
    for ci in dumps:
        t = ci.read_text()
        local = {}
        for title, label, rest in NODE.findall(t):
            if "ellipse" not in rest:
                f = label.split("\\n")[1].rsplit(":", 2)[0]
                p = pathlib.Path(f) if pathlib.Path(f).is_absolute() else ROOT / f
                local[title] = str(p.resolve().relative_to(ROOT)) if p.exists() else f
        units.append((local, EDGE.findall(t)))
        defined.update(local)
    contract, calls = contract_names(), {}
    for local, edges in units:
        for a, b in edges:
            fa, fb = local.get(a), local.get(b, defined.get(b))
            if fa and fb and fa != fb and b not in contract:
                calls.setdefault(fa, set()).add(fb)
    return calls


def circles(calls):
    found = []
    for start in sorted(calls):
        path, todo, seen = {}, [(f, start) for f in calls[start]], set()
        while todo:
            f, via = todo.pop()
            if f in seen:
                continue
            seen.add(f)
            path[f] = via
            if f == start:
                chain, g = [start], via
                while g != start:
                    chain.append(g)
                    g = path[g]
                found.append(" -> ".join([start] + chain[::-1][:-1] + [start]))
                break
            todo += [(g, f) for g in calls.get(f, ())]
    return found


def main():
    build = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "build").resolve()
    with tempfile.TemporaryDirectory() as tmp:
        dumps = callgraph(build, pathlib.Path(tmp))
        arm = build / "arm"
        images = [arm / b / "obj" for b in ("s32k144", "stm32f407", "mps2hil") if (arm / b).exists()]
        graphs = {"host": file_calls(dumps)}
        for img in images:
            graphs[img.parent.name] = file_calls([ci for d in (img, arm / "obj" / "firmware")
                                                  for ci in d.rglob("*.ci")])
    bad = 0
    for name, calls in graphs.items():
        c = circles(calls)
        n_edges = sum(len(v) for v in calls.values())
        print(f"{name}: {len(calls)} files calling {n_edges} others, {len(c)} circles")
        for line in c:
            print("  " + line)
        bad += len(c)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
