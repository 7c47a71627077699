#!/usr/bin/env python3
"""ctest scripts.tutorial: runs docs/tutorial.md, so that the tutorial cannot rot.

Usage: test_tutorial.py CLI SOURCE_DIR   (or IMPACTKIT_CLI / IMPACTKIT_SOURCE_DIR in the env)

The tutorial's fenced blocks, in order, in an empty temporary directory, with the directory of CLI
first on PATH (so `impactkit` is this tree's built CLI; nothing is rebuilt):
- ```sh            run with bash -euo pipefail; any non-zero exit fails the test;
- <!-- file: NAME --> then ```yaml (or any fence): the block is written to NAME;
- <!-- expect --> then ```text: every non-blank line must occur in the output of the last sh block;
- ```console       the one-time setup (clone, build, PATH): not run; every scripts/... and docs/...
                   path the tutorial names must exist in SOURCE_DIR, and the built CLI must be
                   build-tree/cli/impactkit as the setup block says;
- ```python        run with /usr/bin/python3 (IMPACTKIT_TEST_PYTHON overrides it) with the build
                   tree's package (build-tree/python) on PYTHONPATH, like an sh block (its output
                   is the last output); skipped, and said so, when the tree has no Python module
                   (IMPACTKIT_PYTHON=OFF).
"""
import os
import re
import subprocess
import sys
import tempfile

FENCE = re.compile(r"^```(\w*)\s*$")
MARKER = re.compile(r"^<!--\s*(file:\s*(\S+)|expect)\s*-->\s*$")


def parse(text):
    """Blocks as (kind, info, body): kind is the fence language, info the preceding marker."""
    blocks, lines, i, marker = [], text.split("\n"), 0, None
    while i < len(lines):
        m = MARKER.match(lines[i])
        if m:
            marker = ("file", m.group(2)) if m.group(2) else ("expect", None)
            i += 1
            continue
        f = FENCE.match(lines[i])
        if f:
            body = []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            blocks.append((f.group(1), marker, "\n".join(body) + "\n"))
            marker = None
        elif lines[i].strip():
            marker = None  # a marker applies only to the block right after it
        i += 1
    return blocks


def main():
    cli = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("IMPACTKIT_CLI", "")
    src = sys.argv[2] if len(sys.argv) > 2 else os.environ.get("IMPACTKIT_SOURCE_DIR", "")
    if not (cli and os.access(cli, os.X_OK) and src):
        print("usage: test_tutorial.py CLI SOURCE_DIR", file=sys.stderr)
        return 2
    cli = os.path.abspath(cli)
    tutorial = os.path.join(src, "docs", "tutorial.md")
    with open(tutorial) as f:
        text = f.read()
    blocks = parse(text)
    failures = []

    # The setup block is not run; what it names must exist.
    if os.path.basename(cli) != "impactkit" or os.path.basename(os.path.dirname(cli)) != "cli":
        failures.append(f"the built CLI {cli} is not <build>/cli/impactkit as the setup block says")
    for p in sorted(set(re.findall(r"(?<![\w/.])((?:scripts|docs)/[\w./-]*\w)", text))):
        if not os.path.exists(os.path.join(src, p)):
            failures.append(f"the tutorial names {p}, which does not exist")
    for kind, _, body in blocks:
        if kind == "console":
            for p in re.findall(r"(?<![\w/.])((?:scripts|build)/[\w./-]*\w)", body):
                if p.startswith("scripts/") and not os.path.exists(os.path.join(src, p)):
                    failures.append(f"setup block: {p} does not exist")
    # Relative links from docs/ must resolve too.
    for link in re.findall(r"\]\(([^)\s#]+)\)", text):
        if not re.match(r"\w+://", link) and not os.path.exists(os.path.join(src, "docs", link)):
            failures.append(f"broken link in the tutorial: {link}")

    n_sh = sum(1 for k, _, _ in blocks if k == "sh")
    if n_sh < 8:
        failures.append(f"only {n_sh} sh blocks: the parser or the tutorial is broken")
    env = dict(os.environ, PATH=os.path.dirname(cli) + os.pathsep + os.environ.get("PATH", ""))
    # The Python blocks: the build tree's package (<build>/python/impactkit beside <build>/cli).
    python = os.environ.get("IMPACTKIT_TEST_PYTHON", "/usr/bin/python3")
    python_dir = os.path.join(os.path.dirname(os.path.dirname(cli)), "python", "impactkit")
    env["PYTHONPATH"] = os.path.dirname(python_dir) + (
        os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["MPLBACKEND"] = "Agg"
    with tempfile.TemporaryDirectory(prefix="impactkit-tutorial-") as work:
        last_output = None
        for n, (kind, marker, body) in enumerate(blocks, 1):
            if marker and marker[0] == "file":
                with open(os.path.join(work, marker[1]), "w") as f:
                    f.write(body)
            elif marker and marker[0] == "expect":
                if last_output is None:
                    failures.append(f"block {n}: an expect block before any command")
                    continue
                for line in body.splitlines():
                    if line.strip() and line.strip() not in last_output:
                        failures.append(f"block {n}: expected '{line.strip()}' in the output of the "
                                        f"command before it")
            elif kind in ("sh", "python"):
                if kind == "python":
                    if not os.path.isdir(python_dir):
                        print(f"block {n}: skipped (no Python module in {python_dir})")
                        last_output = None
                        continue
                    command = [python, "-c", body]
                else:
                    command = ["bash", "-euo", "pipefail", "-c", body]
                r = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True)
                last_output = r.stdout + r.stderr
                print(f"$ {body.strip()}\n{last_output}", end="" if last_output.endswith("\n") else "\n")
                if r.returncode != 0:
                    failures.append(f"block {n} exited {r.returncode}:\n{body}")
                    break  # later blocks depend on this one
    for f in failures:
        print(f"FAIL: {f}", file=sys.stderr)
    if failures:
        return 1
    print(f"docs/tutorial.md: {n_sh} command blocks ran")
    return 0


if __name__ == "__main__":
    sys.exit(main())
