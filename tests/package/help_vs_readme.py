#!/usr/bin/python3
"""The README's synopsis lines against `airbrake CMD --help`.

Every line of a ```sh block of README.md that starts with `airbrake CMD`
names options; each of them must appear in the help text of that
subcommand (`airbrake dbc show ...` is checked against `airbrake dbc --help`),
and `airbrake --help` must list every subcommand the README shows. Lines
with `...` continue the previous command's options.

Usage: help_vs_readme.py AIRBRAKE README.md
"""
import re
import subprocess
import sys


def main():
    airbrake, readme = sys.argv[1], sys.argv[2]
    text = open(readme).read()
    blocks = re.findall(r"```sh\n(.*?)```", text, re.S)
    lines = []
    prev = None
    for b in blocks:
        for raw in b.splitlines():
            line = raw.split("#")[0].rstrip()
            m = re.match(r"\s*airbrake\s+([a-z]+)", line)
            if m:
                prev = m.group(1)
                lines.append((prev, line))
            elif prev and re.match(r"\s+\[?--", line):  # continuation line
                lines.append((prev, line))
    if not lines:
        sys.exit("help_vs_readme: no synopsis lines found in %s" % readme)
    top = subprocess.run([airbrake, "--help"], capture_output=True, text=True).stdout
    problems, checked = [], 0
    helps = {}
    for cmd, line in lines:
        if cmd not in helps:
            p = subprocess.run([airbrake, cmd, "--help"], capture_output=True, text=True)
            helps[cmd] = p.stdout + p.stderr if p.returncode == 0 else None
            if p.returncode != 0:
                problems.append("airbrake %s --help: exit %d" % (cmd, p.returncode))
            if not re.search(r"^\s+%s\s" % re.escape(cmd), top, re.M):
                problems.append("airbrake --help does not list '%s'" % cmd)
        h = helps[cmd]
        if h is None:
            continue
        for opt in sorted(set(re.findall(r"(--[a-z][a-z0-9-]*)", line))):
            checked += 1
            if not re.search(r"(?<![a-z0-9-])%s(?![a-z0-9-])" % re.escape(opt), h):
                problems.append("README: `%s` has %s, `airbrake %s --help` does not" % (line.strip()[:70], opt, cmd))
    print("help_vs_readme: %d synopsis lines, %d subcommands, %d options checked" % (len(lines), len(helps), checked))
    for p in problems:
        print("MISMATCH", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
