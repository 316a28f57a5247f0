#!/usr/bin/python3
"""check_report -- looks inside an `airbrake diagnose --report` page without a
browser (Debian's chromium is ~290 MB installed: too large for CI): every
inline SVG parses as XML and is non-empty, the error-fall chart holds the
series "RMSE after each step" with one point per step and the noise floor,
the measured-vs-model plots name both models, the fitted-values table is
there.  usage: check_report.py REPORT.html STEPS   (exit 0 / 1 with why)"""
import re
import sys
import xml.etree.ElementTree as ET


def main():
    html = open(sys.argv[1], encoding="utf-8").read()
    steps = int(sys.argv[2])
    svgs = re.findall(r"<svg\b.*?</svg>", html, re.S)
    if len(svgs) < 2:
        return "fewer than 2 SVG plots"
    for i, s in enumerate(svgs):
        try:
            root = ET.fromstring(s)
        except ET.ParseError as e:
            return "SVG %d does not parse: %s" % (i, e)
        if not list(root.iter("{http://www.w3.org/2000/svg}path")):
            return "SVG %d has no path: empty plot" % i
    m = re.search(r"<div class='errfall'>(.*?)</div>", html, re.S)
    if not m:
        return "no error-fall chart"
    fall = m.group(1)
    for want in ("RMSE after each step", "noise floor", "noise estimate", "base"):
        if want not in fall:
            return "error-fall chart lacks '%s'" % want
    # point type 7 is drawn as gpPt6: one per step, plus one in the key
    pts = len(re.findall(r"<use xlink:href='#gpPt6' transform=", fall)) - 1
    if pts != steps + 1:
        return "error-fall chart: %d points, want %d" % (pts, steps + 1)
    for want in ("id='verdict'", "id='fitted'", "selected model", "measured"):
        if want not in html:
            return "page lacks %s" % want
    print("report ok: %d SVG plots, error fall with %d steps" % (len(svgs), steps))
    return None


if __name__ == "__main__":
    why = main()
    if why:
        print("check_report: " + why)
        sys.exit(1)
