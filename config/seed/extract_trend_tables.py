#!/usr/bin/env python3
"""Regenerate config/seed/appendix_{d,e}/<maneuver>.toml from the seed's OCR text.

Usage: python3 config/seed/extract_trend_tables.py [SEED_TXT]
(default /work/shared/seed/000_a7e237b333ce367a.txt). Writes next to this script.

Every number is copied as printed; the scale factor of the column header is stored
separately (`scale`), so b = printed * scale. Repairs and header corrections are listed
explicitly below (REPAIRS, SCALE_FIXES, DAMAGED) and copied into each file's [[repairs]]
array; docs/seed-data.md explains each one.
"""
import os
import re
import sys

SEED = sys.argv[1] if len(sys.argv) > 1 else "/work/shared/seed/000_a7e237b333ce367a.txt"
OUT = os.path.dirname(os.path.abspath(__file__))
LINES = open(SEED, encoding="utf-8").read().split("\n")
DOC = "Maneuvering Fruit Fly Flight, TU Delft MSc thesis, 2014 (OCR text)"
SEED_FILE = os.path.basename(SEED)

# Title line (1-based) of each table.
TABLES = {
    "D": {"fx_back": 2508, "fx_forward": 2545, "fy": 2582, "fz_up": 2619,
          "mx": 2656, "my_down": 2693, "my_up": 2730, "mz": 2767},
    "E": {"fx_back": 2844, "fx_forward": 2881, "fy": 2917, "fz_up": 2954,
          "mx": 2991, "my_down": 3028, "my_up": 3063, "mz": 3100},
}
CAPTION = {"fx_back": "F_x back", "fx_forward": "F_x forward", "fy": "F_y", "fz_up": "F_z up",
           "mx": "M_x", "my_down": "M_y down", "my_up": "M_y up", "mz": "M_z"}
SYMMETRIC = {"fx_back": True, "fx_forward": True, "fz_up": True, "my_down": True,
             "my_up": True, "fy": False, "mx": False, "mz": False}
QUANTITY = {m: ("M*" if m.startswith("m") else "F*") for m in CAPTION}
ANGLE = {"theta": "deviation", "eta": "rotation", "phi": "stroke"}
COUNT = {"deviation": 13, "rotation": 15, "stroke": 11}

# Sample sizes: table N (App. D/E), §9.2 prose (chapter 9) and §10.2 prose (chapter 10).
N_PROSE = {
    "D": {"fx_forward": 70, "fx_back": 204, "fy": 455, "fz_up": 414, "mx": 330,
          "my_down": 57, "my_up": 141, "mz": 422},
    "E": {"fx_forward": 77, "fx_back": 197, "fy": 455, "fz_up": 405, "mx": 330,
          "my_down": 81, "my_up": 117, "mz": 422},
}
# F*max / M*max (printed mantissa, ·10^-4) and factor.
# App. D: from the range lines under each table. App. E: from §10.2 prose (line 1680).
RANGE = {
    "D": {"fx_back": (-0.4015, 1.2), "fx_forward": (0.5038, 1.2), "fy": (0.4685, 1.2),
          "fz_up": (-0.656, 0.666), "mx": (0.2067, 1.0667), "my_down": (-0.2655, 1.2),
          "my_up": (0.2691, 1.2), "mz": (0.4233, 1.2)},
    "E": {"fx_back": (-0.4522, 1.2), "fx_forward": (0.2412, 1.2), "fy": (0.4019, 1.2),
          "fz_up": (-0.8327, 0.9333), "mx": (0.2145, 0.9333), "my_down": (-0.2412, 1.0667),
          "my_up": (0.2626, 1.2), "mz": (0.4109, 0.9333)},
}
PROSE_LINE = 1680
# How the App. E range lines read (for comparison; None = line missing/illegible).
E_RANGE_LINE = {"fx_back": -0.4522, "fx_forward": None, "fy": 0.4019, "fz_up": -0.7772,
                "mx": None, "my_down": None, "my_up": 0.2397, "mz": 0.3835}
E_FACTOR_PROSE = {"fx_back": 1.2, "fx_forward": 1.2, "fy": 1.2, "fz_up": 0.93, "mx": 0.93,
                  "my_down": 1.07, "my_up": 1.2, "mz": 0.93}
RANGE_NOTES = {
    ("E", "my_down"): "§10.2 prints M*max = +0.2412e-4 for M_y down and -0.2626e-4 for M_y up; "
                      "the signs are swapped against App. D's range lines, the App. E M_y up "
                      "range line (+0.2397e-4) and the kinematics (M_y down shifts the mean "
                      "stroke angle backwards, which needs M* < 0 with these b). Sign corrected.",
    ("E", "my_up"): "§10.2 prints -0.2626e-4; sign corrected to + (see my_down).",
    ("E", "fz_up"): "Range line reads -0.7772e-4, factor 0.9333; §10.2 prose -0.8327e-4, 0.93. "
                    "The prose value reproduces the factor by the rig limit (|phi| reaches 90 deg "
                    "between 0.9333 and 1.0 times F*max); the range-line value does not.",
    ("E", "mz"): "Range line reads 0.3835e-4; §10.2 prose 0.4109e-4. The prose value reproduces "
                 "the factor 0.9333 by the rig limit (right-wing phi 89.9 deg at 0.9333, 91.1 deg "
                 "at 1.0); the range-line value does not.",
    ("E", "mx"): "Range line partly illegible ('0: 0.2 ... 02 e-4'); §10.2 prose 0.2145e-4.",
    ("E", "fx_forward"): "Range line missing in App. E; §10.2 prose 0.2412e-4.",
    ("D", "fz_up"): "Range line garbled ('| : -0.656 | e-4], fac | or: 0.666'). The factor is not "
                    "reproduced by the rig limit with these numbers (max |phi| 82.6 deg at 0.666).",
    ("D", "my_down"): "Range line reads '0:-0.265 | 5 e-4': -0.2655e-4.",
}

# Entry repairs: (appendix, maneuver, column header index, seed line) -> (printed, value, why)
REPAIRS = {
    ("D", "fz_up", 1, 2625): ("-0.0314 8", "-0.0314",
        "stray OCR character '8' after a complete 4-decimal entry"),
    ("D", "fy", 1, 2597): ("008491", "0.8491",
        "6 characters as in '0.8491' with the '.' read as '0'; every entry has 4 decimals; a "
        "minus sign would make 7 characters. Residual risk: the sign (|b·F*max·1.2| = 0.048 rad "
        "on the P12 term)"),
    ("D", "mx", 4, 2675): ("-1.1.294", "-1.1294",
        "spurious '.' in a 4-decimal entry; neighbours have the same size"),
}
# Header scale corrections: (appendix, maneuver, column index) -> (printed, used, why)
SCALE_FIXES = {
    ("D", "fy", 1): (1e4, 1e3,
        "with the printed 1e4 the left rotation angle reaches -157..373 deg at 1.2 F*max "
        "(wing flipped over); with 1e3 it spans 34..146 deg. App. E F_y prints the same header "
        "over mantissas ten times smaller."),
    ("D", "fy", 4): (1e4, 1e3,
        "with the printed 1e4 the right rotation angle reaches -187..212 deg at 1.2 F*max; "
        "with 1e3 it spans 4..155 deg (see left column)."),
    ("E", "mz", 3): (1e4, 1e3,
        "with the printed 1e4 the right wing reaches theta = 200 deg at 0.9333 M*max; with 1e3 "
        "the right-wing phi peaks at 89.9 deg at 0.9333 and 91.1 deg at 1.0 M*max: exactly the "
        "stated rig-limited factor 0.9333 and the §10.2 remark that the right wing goes beyond "
        "90 deg. Same for all three right-wing columns."),
    ("E", "mz", 4): (1e4, 1e3, "see the right-wing deviation column: 1e4 gives eta -159..368 deg."),
    ("E", "mz", 5): (1e4, 1e3, "see the right-wing deviation column: 1e4 gives phi -160..244 deg."),
}
# Tables that are not used; the default model takes App. D for these maneuvers.
DAMAGED = {
    ("E", "fx_forward"): "stroke labels misplaced; theta column has 28 entries (26 expected), eta "
        "27 (30 expected). The last two theta entries (-0.0601, -0.3236, lines 2911-2912) sit "
        "where eta's upstroke is two short, but the downstroke eta has 14 of 15 entries and the "
        "lost entry's position is not evident.",
    ("E", "my_down"): "stroke labels misplaced; theta 27, eta 27, phi 21 entries (26, 30, 22 "
        "expected); the downstroke/upstroke split and the positions of the lost entries are "
        "not evident.",
    ("E", "my_up"): "eta upstroke has 14 of 15 entries: the cell of row 12 (line 3093) is empty; "
        "its value is not recoverable.",
    ("E", "mx"): "the right-wing stroke (phi_R) upstroke rows 1-10 (lines 3010-3019) are digit "
        "for digit identical to App. D's phi_R upstroke rows 1-10 (lines 2675-2684), while the "
        "headers differ (1e4 here, 1e3 in App. D): a copy, so the chapter-10 values of that "
        "column are unknown. All counts are right and the file parses, but the default model "
        "substitutes App. D.",
}

NUM = re.compile(r"^-?\d+\.\d+$")


def cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def parse(app, man):
    t = TABLES[app][man]
    hdr = cells(LINES[t + 1])[1:]
    cols = [[] for _ in hdr]
    n = t + 3  # first data line (1-based)
    meta = []
    while LINES[n - 1].startswith("|"):
        c = cells(LINES[n - 1])
        if c[0].startswith("$N") or "range" in LINES[n - 1]:
            meta.append((n, LINES[n - 1]))
        else:
            for j in range(len(hdr)):
                v = c[j + 1].replace("$", "").strip() if j + 1 < len(c) else ""
                if v:
                    cols[j].append((n, v))
        n += 1
    return hdr, cols, meta, t, n - 1


def header_info(h):
    m = re.search(r"b_\{\\(theta|eta|phi)(?:_\{([LR])\})?\} \\cdot 10\^\{(\d)\}", h)
    sym = {"theta": "θ", "eta": "η", "phi": "φ"}[m.group(1)]
    wing = {"L": "left", "R": "right", None: "both"}[m.group(2)]
    sub = sym + ("_" + m.group(2) if m.group(2) else "")
    return ANGLE[m.group(1)], wing, float(10 ** int(m.group(3))), f"b_{sub}·10^{m.group(3)}"


def q(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def fmt_list(vals):
    return "[" + ", ".join(vals) + "]"


def write(app, man):
    hdr, cols, meta, first, last = parse(app, man)
    key = (app, man)
    damaged = DAMAGED.get(key)
    repairs = []
    out = []
    appendix = "Appendix D" if app == "D" else "Appendix E"
    model = "chapter 9 model (erroneous rotational force)" if app == "D" else \
        "chapter 10 model (corrected rotational force)"
    n_table = None
    for _, l in meta:
        m = re.search(r"\$N=(\d+)\$", l)
        if m:
            n_table = int(m.group(1))
    fmax, factor = RANGE[app][man]
    status = "damaged" if damaged else None
    body = []
    complete = True
    for j, h in enumerate(hdr):
        angle, wing, scale_printed, header = header_info(h)
        scale = scale_printed
        if (app, man, j) in SCALE_FIXES:
            p, scale, why = SCALE_FIXES[(app, man, j)]
            assert p == scale_printed
            repairs.append((f"{wing} {angle} column header", f"{header} (scale {p:g})",
                            f"scale {scale:g}", why))
        vals = []
        for (ln, v) in cols[j]:
            r = REPAIRS.get((app, man, j, ln))
            if r:
                assert r[0] == v, (r, v)
                repairs.append((f"{wing} {angle}, seed line {ln}", v, r[1], r[2]))
                v = r[1]
            vals.append((ln, v))
        n = COUNT[angle]
        tbl = wing + "." + angle
        body.append(f"\n[{tbl}]")
        body.append(f"header = {q(header)}")
        body.append(f"scale_printed = {scale_printed:.0e}".replace("e+0", "e"))
        body.append(f"scale = {scale:.0e}".replace("e+0", "e"))
        ok = len(vals) == 2 * n and all(NUM.match(v) for _, v in vals)
        if ok:
            body.append(f"seed_lines = [{vals[0][0]}, {vals[-1][0]}]")
            body.append(f"down = {fmt_list([v for _, v in vals[:n]])}")
            body.append(f"up = {fmt_list([v for _, v in vals[n:]])}")
        else:
            complete = False
            body.append(f"# {len(vals)} entries printed, {2 * n} expected: not usable.")
            body.append("raw = " + fmt_list([q(f"{ln}: {v}") for ln, v in vals]))
    if status is None:
        status = "repaired" if repairs else "ok"
    if not complete:
        assert damaged, key
    out.append(f"# {appendix}, trend table \"{CAPTION[man]}\" of the {model}.")
    out.append("# Generated by config/seed/extract_trend_tables.py from the seed text; do not "
               "edit by hand.")
    out.append("# b = printed × scale (rad per unit of the non-dimensional force or moment);")
    out.append("# rows are Legendre coefficients n = 0.. of the downstroke and the upstroke.")
    out.append("")
    out.append(f"maneuver = {q(man)}")
    out.append(f"appendix = {q(app)}")
    out.append(f"status = {q(status)}")
    out.append(f"symmetric = {'true' if SYMMETRIC[man] else 'false'}")
    if damaged:
        out.append(f"defect = {q(damaged)}")
        out.append('substitute = "D"')
    out.append("")
    out.append("[provenance]")
    out.append(f"document = {q(DOC)}")
    out.append(f"seed_file = {q(SEED_FILE)}")
    out.append(f"table = {q(appendix + ' table ' + repr(CAPTION[man]).replace(chr(39), ''))}")
    out.append(f"section = {q(appendix + ', Maneuvering Flight Model Chapter ' + ('9' if app == 'D' else '10'))}")
    out.append(f"seed_lines = [{first}, {last}]")
    out.append('units = "rad per unit F* (force maneuvers) or M* (moment maneuvers)"')
    out.append("")
    out.append("[sample]")
    out.append("# Number of maneuvering wingbeats behind the trend lines.")
    out.append(f"n_table = {n_table if n_table is not None else -1}" if n_table is not None
               else "# n_table: not printed (table damaged)")
    out.append(f"n_prose = {N_PROSE[app][man]}")
    out.append(f"prose_section = {q('§9.2' if app == 'D' else '§10.2')}")
    out.append("")
    out.append("[range]")
    out.append(f"quantity = {q(QUANTITY[man])}")
    out.append("# Largest |F*| or |M*| of the maneuver group in the data set, signed: max = "
               "max_printed × 10^max_exponent.")
    out.append(f"max_printed = {fmax}")
    out.append("max_exponent = -4")
    out.append("# Multiple of max of the seed's strongest wingbeat (1.2, reduced in steps of "
               "1/15 where the rig limits were hit, §9.3).")
    out.append(f"factor = {factor}")
    out.append("factor_unlimited = 1.2")
    if app == "D":
        rl = [l for _, l in meta if "range" in l]
        out.append(f"source = {q('range line under the table')}")
        out.append(f"range_line = {q(rl[0] if rl else '')}")
    else:
        out.append(f"source = {q(f'§10.2 prose, seed line {PROSE_LINE}')}")
        rl = [l for _, l in meta if "range" in l]
        out.append(f"range_line = {q(rl[0] if rl else '(missing)')}")
        if E_RANGE_LINE[man] is not None:
            out.append(f"range_line_max_printed = {E_RANGE_LINE[man]}")
        out.append(f"factor_prose = {E_FACTOR_PROSE[man]}")
    note = RANGE_NOTES.get(key)
    if note:
        out.append(f"notes = {q(note)}")
    out.extend(body)
    for where, printed, used, why in repairs:
        out.append("\n[[repairs]]")
        out.append(f"where = {q(where)}")
        out.append(f"printed = {q(printed)}")
        out.append(f"used = {q(used)}")
        out.append(f"why = {q(why)}")
    path = os.path.join(OUT, "appendix_" + app.lower(), man + ".toml")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(out) + "\n")
    return path, status


if __name__ == "__main__":
    for app in ("D", "E"):
        for man in TABLES[app]:
            p, s = write(app, man)
            print(f"{s:9s} {os.path.relpath(p, OUT)}")
