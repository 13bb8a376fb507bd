#!/usr/bin/env python3
"""Write us_standard_1976.csv: U.S. Standard Atmosphere 1976 air properties, SI units.

The rows are the altitudes of the table the thesis read ("U.S. Standard Atmosphere Air
Properties - SI units", -1000 m to 80 000 m). Every value is computed here from the
defining equations of the U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562) and then
rounded to the precision of the published table:

    temperature  2 decimals (degC)
    gravity      3 decimals (m/s^2)
    pressure     4 significant figures (Pa)
    density      4 significant figures (kg/m^3)
    viscosity    4 significant figures (Pa*s)

The altitude column is the geometric altitude z; the layer equations use the
geopotential altitude H = r0 z / (r0 + z).

Standard library only. Usage (from the repository root):

    python3 data/atmosphere/generate.py            # (re)write the CSV beside this script
    python3 data/atmosphere/generate.py --check    # exit 1 if the CSV on disk differs
    python3 data/atmosphere/generate.py --stdout   # print the CSV instead of writing it
    python3 data/atmosphere/generate.py --interp 76.2
        # linear interpolation in the rounded table, as the thesis's environment model does
"""

import argparse
import math
import os
import sys

# ---------------------------------------------------------------- constants (1976 standard)
G0 = 9.80665          # m/s^2, sea-level gravity; also g0' in m^2/(s^2 m') for geopotential
R0 = 6356766.0        # m, effective Earth radius used for geopotential altitude
R_STAR = 8.31432      # J/(mol K), universal gas constant as adopted by the 1976 standard
M0 = 28.9644e-3       # kg/mol, sea-level mean molecular weight of air
T0 = 288.15           # K, sea-level temperature
P0 = 101325.0         # Pa, sea-level pressure
BETA = 1.458e-6       # kg/(s m K^1/2), Sutherland constant
SUTH_S = 110.4        # K, Sutherland temperature
KELVIN = 273.15       # K at 0 degC

# Layer bases: geopotential altitude H_b [m'] and molecular-scale temperature gradient L_b [K/m'].
# Valid to H = 84 852 m' (z = 86 km). Below z = 80 km the molecular-weight ratio M/M0 is 1,
# so the molecular-scale temperature equals the kinetic temperature in every row written here.
LAYERS = [
    (0.0, -6.5e-3),
    (11000.0, 0.0),
    (20000.0, 1.0e-3),
    (32000.0, 2.8e-3),
    (47000.0, 0.0),
    (51000.0, -2.8e-3),
    (71000.0, -2.0e-3),
]
H_TOP = 84852.0

# Row altitudes of the published SI table (geometric metres).
ALTITUDES = ([-1000, 0] + list(range(1000, 10001, 1000))
             + [15000, 20000, 25000, 30000, 40000, 50000, 60000, 70000, 80000])

HEADER = ("altitude [m],temperature [degC],gravity [m/s^2],pressure [Pa],"
          "density [kg/m^3],viscosity [Pa*s]")

GMR = G0 * M0 / R_STAR  # hydrostatic constant, K/m'


def geopotential(z):
    """Geopotential altitude H [m'] from geometric altitude z [m]."""
    return R0 * z / (R0 + z)


def _layer_bases():
    """Base temperature and pressure of every layer, chained upward from sea level."""
    bases = []
    t_b, p_b = T0, P0
    for i, (h_b, lapse) in enumerate(LAYERS):
        bases.append((h_b, lapse, t_b, p_b))
        h_next = LAYERS[i + 1][0] if i + 1 < len(LAYERS) else H_TOP
        t_b, p_b = _in_layer(h_next - h_b, lapse, t_b, p_b)
    return bases


def _in_layer(dh, lapse, t_b, p_b):
    t = t_b + lapse * dh
    if lapse == 0.0:
        p = p_b * math.exp(-GMR * dh / t_b)
    else:
        p = p_b * (t_b / t) ** (GMR / lapse)
    return t, p


BASES = _layer_bases()


def properties(z):
    """Unrounded (T [K], g [m/s^2], p [Pa], rho [kg/m^3], mu [Pa s]) at geometric altitude z [m]."""
    h = geopotential(z)
    if h > H_TOP:
        raise ValueError("altitude above 86 km is outside this model")
    # Layer search; altitudes below sea level use the first layer's gradient.
    base = BASES[0]
    for b in BASES:
        if h >= b[0]:
            base = b
    h_b, lapse, t_b, p_b = base
    t, p = _in_layer(h - h_b, lapse, t_b, p_b)
    g = G0 * (R0 / (R0 + z)) ** 2
    rho = p * M0 / (R_STAR * t)
    mu = BETA * t ** 1.5 / (t + SUTH_S)
    return t, g, p, rho, mu


def sig4(x):
    """Round to 4 significant figures and keep them visible: a plain decimal from 1e-4 up
    (``101300``, ``1.225``, ``0.5900``), e-notation below (``1.789e-05``)."""
    s = format(x, ".3e")                  # d.ddde+XX: correct rounding of the binary value
    mantissa, exp = s.split("e")
    e = int(exp)
    if e < -4:
        return f"{mantissa}e{e:+03d}"
    value = float(s)
    return format(value, f".{max(0, 3 - e)}f")


def row_strings(z):
    t, g, p, rho, mu = properties(z)
    return [str(z), format(t - KELVIN, ".2f"), format(g, ".3f"), sig4(p), sig4(rho), sig4(mu)]


def csv_text():
    lines = [HEADER] + [",".join(row_strings(z)) for z in ALTITUDES]
    return "\n".join(lines) + "\n"


def interpolate(text, alt):
    """Linear interpolation between the two table rows that bracket alt (rounded table values)."""
    rows = [[float(v) for v in line.split(",")] for line in text.strip().split("\n")[1:]]
    for lo, hi in zip(rows, rows[1:]):
        if lo[0] <= alt <= hi[0]:
            f = (alt - lo[0]) / (hi[0] - lo[0])
            return [a + f * (b - a) for a, b in zip(lo, hi)]
    raise ValueError("altitude outside the table")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    target = os.path.join(here, "us_standard_1976.csv")
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="compare with the CSV on disk")
    ap.add_argument("--stdout", action="store_true", help="print instead of writing")
    ap.add_argument("--interp", type=float, metavar="ALT", help="print interpolated row at ALT m")
    args = ap.parse_args()

    text = csv_text()
    if args.interp is not None:
        names = HEADER.split(",")
        for name, v in zip(names, interpolate(text, args.interp)):
            print(f"{name:22s} {v!r}")
        return 0
    if args.stdout:
        sys.stdout.write(text)
        return 0
    if args.check:
        with open(target, newline="") as f:
            same = f.read() == text
        print(("identical: " if same else "DIFFERS: ") + target)
        return 0 if same else 1
    with open(target, "w", newline="\n") as f:
        f.write(text)
    print("wrote " + target)
    return 0


if __name__ == "__main__":
    sys.exit(main())
