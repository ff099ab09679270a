"""The doc-test's reading of markdown: which lines are shell lines, the skip mark, synopsis
lines, a failing line named by file and line, the count it prints; and that the project's
docs hold no unmarked line it cannot run (the list, not the run: make test-docs runs them)."""

import io

from satmd_tools.cli import doctest_shell as dt

DOC = """# A page

Text with `./satmd eval` inline: not a shell line.

    ./satmd models
    echo not-a-project-command

<!-- doctest: skip VM only -->

    sudo ip link set vcan0 up

Usage (the mark covered the block above only):

    ./satmd eval --model M [--json]     # a synopsis

```sh
mkdir -p out/x
./satmd study a.toml \\
    --quiet
```

```python
python = "not shell"
```

    m x'' = -k x        (a formula)
"""


def test_shell_lines_marks_and_synopses(tmp_path):
    f = tmp_path / "page.md"
    f.write_text(DOC)
    got = [(ln.line, ln.command, ln.skip) for ln in dt.shell_lines(str(f))]
    assert got == [
        (5, "./satmd models", None),
        (10, "sudo ip link set vcan0 up", "VM only"),
        (14, "./satmd eval --model M [--json]", "synopsis (placeholders)"),
        (17, "mkdir -p out/x", None),
        (18, "./satmd study a.toml --quiet", None),
    ]


def test_a_failing_line_is_named_and_counted(tmp_path):
    lines = [dt.Line("a.md", 3, "true"), dt.Line("a.md", 4, "exit 3"),
             dt.Line("a.md", 5, "sudo reboot", "VM only")]
    out = io.StringIO()
    assert dt.run(lines, timeout=30, out=out) == 1
    text = out.getvalue()
    assert "doc-test: a.md:4: `exit 3` exited 3" in text
    assert "doc-test: ran 2 commands from 1 files" in text and "1 FAILED" in text
    assert "skipped 1 (1 VM only)" in text


def test_project_docs_have_runnable_lines_and_marked_unsafe_ones():
    lines = dt.collect()
    run = [ln for ln in lines if not ln.skip]
    assert len(run) >= 5
    # nothing that needs the VM, a live loop or the whole suite is left unmarked
    for ln in run:
        assert not ln.command.startswith(("sudo", "candump", "cansend")), ln
        assert "vcan" not in ln.command and ln.command not in ("make test", "make run"), ln
        assert not ln.command.rstrip().endswith("&"), ln


def test_each_line_reports_the_cpu_of_its_process_tree():
    # a busy loop in bash's child (a subshell): its CPU is the command's, the sum the run's
    lines = [dt.Line("a.md", 1, "( i=0; while [ $i -lt 300000 ]; do i=$((i + 1)); done )"),
             dt.Line("a.md", 2, "true")]
    out = io.StringIO()
    assert dt.run(lines, timeout=60, out=out) == 0
    import re
    cpus = [float(m) for m in re.findall(r"\(\d+\.\d s, (\d+\.\d) s CPU\)", out.getvalue())]
    assert len(cpus) == 2 and cpus[0] >= 0.1 and cpus[1] < cpus[0]
    total = float(re.search(r"in \d+\.\d s \((\d+\.\d) s CPU\)", out.getvalue()).group(1))
    assert abs(total - sum(cpus)) <= 0.15
