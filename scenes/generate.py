#!/usr/bin/env python3
"""Writes the reference study's cases (Adema 2014, chapter 4) as scene files.

Every case exists at the study's size (scenes/<case>.toml) and reduced
(scenes/reduced/<case>.toml): particles scaled up by a factor k, slot depth
scaled with them, counts scaled by the volume ratio, so a reduced case runs
in minutes on one core. Facts come from ../shared/reference/thesis-cases.md;
choices the study leaves open (furnace profiles, raceway boxes, draw rates)
are made here once, for every case alike, and stated in the header of each
file.

    python3 scenes/generate.py      # rewrites the case files

The scene files are what users read and run; this script only keeps the
many cases consistent. Re-run it after changing it and commit both.
"""

import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
PI = math.pi


def fmt(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"%s"' % v
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v == 0.0:
            return "0.0"
        a = abs(v)
        if a >= 1e5 or a < 1e-3:
            return "%.6g" % v
        return ("%.6f" % v).rstrip("0").rstrip(".") if "." in "%.6f" % v else "%g" % v
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join("%s = %s" % (k, fmt(x)) for k, x in v.items()) + " }"
    raise TypeError(v)


def table(name, d, array=False):
    out = ["[[%s]]" % name if array else "[%s]" % name]
    for k, v in d.items():
        if v is None:
            continue
        out.append("%s = %s" % (k, fmt(v)))
    return "\n".join(out) + "\n"


def rayleigh(d, rho, g, nu):
    """Rayleigh time of a sphere of diameter d [s] (physics.md section 1)."""
    return PI * 0.5 * d * math.sqrt(rho / g) / (0.1631 * nu + 0.8766)


def sphere_volume(d):
    return PI * d ** 3 / 6.0


def write(path, header, blocks):
    text = "".join("# " + l + "\n" if l else "#\n" for l in header.strip("\n").split("\n"))
    text += "\n" + "\n".join(blocks)
    full = os.path.join(HERE, path)
    os.makedirs(os.path.dirname(full), exist_ok=True)
    with open(full, "w") as f:
        f.write(text)


def half_width(points, z):
    for (r0, z0), (r1, z1) in zip(points, points[1:]):
        if z0 <= z <= z1 and z1 > z0:
            return r0 + (z - z0) / (z1 - z0) * (r1 - r0)
    return points[-1][0] if z > points[-1][1] else points[0][0]


def slot_area(points, z0, z1, n=200):
    """Area of one half of a slot between heights z0 and z1 [m^2]."""
    dz = (z1 - z0) / n
    return sum(half_width(points, z0 + (k + 0.5) * dz) * dz for k in range(n))


# ---------------------------------------------------------------------------
# Geometry study (4.3.3) and Case II (4.3.2): the scaled-down furnace.
# Profile (not given in the study; chosen): hearth radius 0.50 m up to the
# tuyere level at 0.45 m, bosh widening to the 0.77 m belly at 1.25-1.65 m,
# shaft narrowing to 0.55 m at the 3.5 m top.
FURNACE = [[0.50, 0.0], [0.50, 0.45], [0.77, 1.25], [0.77, 1.65], [0.55, 3.5]]
RACEWAY_Z = (0.40, 0.65)
CASE2_MATERIALS = [
    table("materials", {"name": "burden", "density": 1000.0, "shear_modulus": 1e7, "poisson": 0.5}, True),
    table("materials", {"name": "wall", "density": 7800.0, "shear_modulus": 1e7, "poisson": 0.5}, True),
    table("materials", {"name": "inner", "density": 7800.0, "shear_modulus": 1e7, "poisson": 0.5}, True),
    table("materials", {"name": "axis", "density": 7800.0, "shear_modulus": 1e7, "poisson": 0.5}, True),
    table("interactions", {"between": ["*", "*"], "restitution": 0.5, "static_friction": 0.4, "rolling_friction": 0.05}, True),
    table("interactions", {"between": ["burden", "burden"], "restitution": 0.5, "static_friction": 0.6, "rolling_friction": 0.05}, True),
    table("interactions", {"between": ["burden", "inner"], "restitution": 0.5, "static_friction": 0.001, "rolling_friction": 0.5}, True),
    table("interactions", {"between": ["burden", "axis"], "restitution": 0.5, "static_friction": 0.0, "rolling_friction": 0.0}, True),
]


# Deadman: cells slower than half the shaft mean descent. The study drew its
# deadman from residence-time pictures; at 0.2 of the shaft mean the reduced
# half slot's slow zone at the axis is a single grid cell, at 0.5 it is the
# zone the pictures show (docs/reproduction.md gives both).
def furnace_observe(z_min, shaft, r_max=0.77, radial="abs_x", nr=10, average_from=None, r_min=None):
    return table("observe", {
        "radial": radial,
        "r_min": r_min,
        "r_max": r_max,
        "z_min": z_min,
        "z_max": 3.5,
        "nr": nr,
        "nz": 28,
        "profile_heights": [1.0, 2.0, 3.0],
        "band": 0.1,
        "shaft": shaft,
        "deadman_fraction": 0.5,
        "average_from": average_from,
        "every": 0.05,
        "hearth": [0.0, RACEWAY_Z[0]],
    })


def geometry_case(key, reduced):
    """(a) half slot, (b) half slot double depth, (c) full slot, (d) pie slice 8 deg, (e) 3D."""
    k = {"a": 3.5, "b": 3.5, "c": 3.5, "d": 1.5, "e": 2.75}[key] if reduced else 1.0
    d = (0.022 if key != "e" else 0.04) * k
    if key == "e" and reduced:
        d = 0.11
    depth = {"a": 0.04, "b": 0.075, "c": 0.04}.get(key)
    if depth is not None:
        depth *= k
    count_full = {"a": 9000, "b": 18000, "c": 18000, "d": 9000, "e": 105000}[key]
    scale = (0.022 if key != "e" else 0.04) / d
    count = int(round(count_full * (scale ** 3 if key in "de" else scale ** 2)))
    # Draw: bulk descent speed in the belly (full: 0.01 m/s, 3.45 m in the
    # study's 345 s; reduced: 0.05 m/s so a CI-sized run renews the shaft).
    v_d = 0.05 if reduced else 0.01
    end = 30.0 if reduced else 345.0
    belly = 0.77
    if key in "abc":
        sides = 2 if key == "c" else 1
        area = belly * depth * sides
    elif key == "d":
        area = 0.5 * math.radians(8.0) * belly ** 2
    else:
        area = PI * belly ** 2
    rate_total = v_d * area * 0.6
    name = {"a": "half-slot", "b": "half-slot-thick", "c": "full-slot", "d": "pie-slice", "e": "full-3d"}[key]
    title = {
        "a": "(a) half-diameter slot, frictionless axis wall",
        "b": "(b) half-diameter slot, double thickness",
        "c": "(c) full-diameter slot",
        "d": "(d) pie slice of 8 degrees",
        "e": "(e) full 3D furnace, ring raceway",
    }[key]
    header = f"""
Geometry study {title} (Adema 2014, 4.3.3){', reduced' if reduced else ''}.
Spheres of {d:.4g} m{f' (the study: {0.022 if key != "e" else 0.04} m, scaled by {k})' if reduced else ''}, properties of Case II; periodic
front/back where the geometry has them; coke-free single-material burden
removed at a set volumetric rate from raceway volumes at the wall just
above the hearth ({'a ring' if key == 'e' else 'a box per wall'}); layers charged at the stock line.
Particles: {count} in the initial bed (the study: {count_full}).
Draw: bulk descent {v_d} m/s in the belly ({rate_total:.4g} m3/s of solid in total).
Deadman: measured above the tuyeres (the study: "a deadman above the
tuyeres ... mostly caused by the geometry"), from z = {RACEWAY_Z[1]} m.
Profile (not given in the study; chosen): hearth r 0.50 m to 0.45 m,
bosh to the 0.77 m belly at 1.25-1.65 m, shaft to 0.55 m at 3.5 m.
"""
    blocks = [
        table("scene", {"name": f"geometry-{key}-{name}" + ("-reduced" if reduced else ""),
                        "description": f"Geometry study {title}" + (", reduced" if reduced else ""), "seed": 7}),
        # Reduced: a quarter of the Rayleigh time (8 steps per impact at the
        # 3 m/s of a charged layer's fall; the builder's floor is 5).
        table("run", {"end_time": end, "dt": round(0.25 * rayleigh(d, 1000.0, 1e7, 0.5), 7) if reduced else None,
                      "dt_fraction": 0.2, "max_speed": 10.0, "impact_speed": 3.0}),
        table("contact", {"rolling": "epsd"}),
    ] + CASE2_MATERIALS + [
        table("templates", {"name": "sphere", "material": "burden", "diameter": d}, True),
    ]
    mode = {"a": "half_slot", "b": "half_slot", "c": "slot", "d": "pie_slice", "e": "revolution"}[key]
    wall = {"name": "furnace", "kind": "profile", "mode": mode, "material": "wall", "points": FURNACE}
    if mode == "half_slot":
        wall["side_material"] = "axis"
    if mode == "pie_slice":
        wall["angle_deg"] = 8.0
        wall["side_material"] = "inner"
        # Cut the tip where the slice is 1.5 particle diameters wide.
        wall["tip_cut"] = round(1.5 * d / math.radians(8.0), 4)
    blocks.append(table("walls", wall, True))
    blocks.append(table("walls", {"name": "hearth-bottom", "kind": "plane", "material": "wall", "point": [0, 0, 0], "normal": [0, 0, 1]}, True))
    if depth is not None:
        blocks.append(table("periodic", {"y": [0.0, depth]}))
    # Initial bed: layers of equal height, tags 0, 1, 2, ... up to 2.9 m.
    z_top = 2.7
    n_layers = 8
    lay_h = z_top / n_layers
    if key in "abc":
        width_fn = lambda z0, z1: slot_area(FURNACE, z0, z1) * (2 if key == "c" else 1) * depth
    elif key == "d":
        width_fn = lambda z0, z1: sum(0.5 * math.radians(8.0) * (half_width(FURNACE, z0 + (j + 0.5) * (z1 - z0) / 50) ** 2 - wall["tip_cut"] ** 2) * (z1 - z0) / 50 for j in range(50))
    else:
        width_fn = lambda z0, z1: sum(PI * half_width(FURNACE, z0 + (j + 0.5) * (z1 - z0) / 50) ** 2 * (z1 - z0) / 50 for j in range(50))
    total_vol = width_fn(0.0, z_top)
    for j in range(n_layers):
        z0, z1 = j * lay_h, (j + 1) * lay_h
        # A loose lattice holds only part of a settled layer (one row in a
        # thin periodic slot): the initial bed settles low and charging tops
        # it up to the stock line within the first seconds.
        fill = {"a": 0.25, "b": 0.40, "c": 0.26, "d": 0.19, "e": 0.29}[key] if reduced else 0.3
        n = int(round(fill * count * width_fn(z0, z1) / total_vol))
        if key in "abc":
            lo = [0.0 if key != "c" else -0.77, 0.0, z0 + 0.5 * d]
            hi = [0.77, depth, z1]
        else:
            lo = [-0.77, -0.77, z0 + 0.5 * d]
            hi = [0.77, 0.77, z1]
        # The lattice (a loose cubic packing) fills the part of the box
        # inside the furnace; boxes are 25 % taller than the settled layer.
        lo[2] = 1.25 * z0 + 0.5 * d
        hi[2] = 1.25 * z1
        blocks.append(table("insert", {"template": "sphere", "method": "lattice", "count": n, "min": lo, "max": hi, "tag": j}, True))
    # Raceways at the wall just above the hearth.
    rz0, rz1 = RACEWAY_Z
    if key == "e":
        blocks.append(table("sinks", {"name": "raceway", "kind": "ring", "r_in": 0.36, "r_out": 0.70, "z_min": rz0, "z_max": rz1,
                                      "rate": rate_total, "reason": "raceway", "start": 1.0}, True))
    elif key == "d":
        blocks.append(table("sinks", {"name": "raceway", "kind": "ring", "r_in": 0.36, "r_out": 0.70, "z_min": rz0, "z_max": rz1,
                                      "rate": rate_total, "reason": "raceway", "start": 1.0}, True))
    else:
        sides = [1] if key != "c" else [1, -1]
        for s in sides:
            lo = [0.36, -1.0, rz0] if s > 0 else [-0.70, -1.0, rz0]
            hi = [0.70, 1.0, rz1] if s > 0 else [-0.36, 1.0, rz1]
            blocks.append(table("sinks", {"name": "raceway-right" if s > 0 else "raceway-left", "kind": "box", "min": lo, "max": hi,
                                          "rate": rate_total / len(sides), "reason": "raceway", "start": 1.0}, True))
    # Charging: one material, layers as thick as the initial ones.
    layer_n = int(round(count * width_fn(2.6, 2.6 + lay_h) / total_vol))
    charging = {"stock_level": 2.9, "release_z": 3.0, "velocity": [0.0, 0.0, -0.5], "probe": [0.0, 0.5], "first_tag": n_layers}
    if key in "ab":
        charging["mirror"] = False
    if key in "de":
        charging["geometry"] = "ring"
    blocks.append(table("charging", charging))
    zone_r = 0.53
    blocks.append("[[charging.layers]]\ntemplate = \"sphere\"\nzones = [%s]\n" % fmt({"r_min": 0.0, "r_max": zone_r, "count": layer_n}))
    radial = "cylindrical" if key in "de" else "abs_x"
    blocks.append(furnace_observe(RACEWAY_Z[1], [2.0, 2.8], radial=radial, average_from=8.0 if reduced else 100.0))
    blocks.append(table("output", {"series_every": 0.5, "particles_every": end / 12, "checkpoint_every": 20000}))
    write(("reduced/" if reduced else "") + f"geometry-{key}-{name}.toml", header, blocks)



# ---------------------------------------------------------------------------
# Case II (4.3.2): 15 degree pie slice of the scaled-down furnace, four
# particle shapes, "inner" side planes (low sliding, high rolling friction
# to imitate the bed continuing beyond them), outlet in the side wall.
SHAPES = {
    # name: (template shape, member diameter, overall width) [m]; ~0.022 m across.
    "spheres": ("sphere", 0.022, None),
    "bipyramid": ("bipyramid6", 0.013, 0.022),
    "cube": ("cube8", 0.014, 0.022),
    "elongated": ("elongated3", 0.016, 0.022 * 1.45),
}


SIDE_PHYSICAL = "physical walls with the particle-particle coefficients (the study's variant f)"
SIDE_INNER = '"inner" walls, static friction 0.001 and rolling friction 0.5 (imitating the bed beyond them)'


def case2(shape, physical_walls, reduced):
    # Reduced: particles twice the study's. At 2.5x the hearth channel
    # between the cut tip (r = 0.315 m) and the hearth wall (0.50 m) was 3.4
    # particles wide, and the beds jammed in the bosh above it (spheres and
    # elongated alike, 40 s runs); at 2x it is 5.6 particles wide. Cubes and
    # the physical side walls still jam at 2x (the cube bed after about
    # 12 s, the physical-wall bed at about 8 s); they are reduced 1.6x, a
    # channel 8.5 particles wide, where both flow through 30 s.
    k = (1.6 if shape == "cube" or physical_walls else 2.0) if reduced else 1.0
    kind, dm, width = SHAPES[shape]
    dm *= k
    width = width * k if width else None
    across = 0.022 * k
    angle = 15.0
    tip = round(1.5 * across / math.radians(angle), 4)
    # Volume of one particle and of the slice; counts from a solid fraction 0.58.
    vol_slice = lambda z0, z1: sum(0.5 * math.radians(angle) * (half_width(FURNACE, z0 + (j + 0.5) * (z1 - z0) / 60) ** 2 - tip ** 2) * (z1 - z0) / 60 for j in range(60))
    vp = sphere_volume(across) * (1.0 if shape == "spheres" else 0.75)
    layer_n = int(round(1500 / k ** 3))  # the study: layers of 1500
    name = f"case-ii-pie-{shape}" + ("-physical-walls" if physical_walls else "")
    header = f"""
Case II (Adema 2014, 4.3.2){', reduced' if reduced else ''}: a {angle:.0f} degree pie slice of a scaled-down
furnace, 3.5 m high, radius up to 0.77 m, the tip at the axis cut where the
slice is 1.5 particles wide (r = {tip} m); particles: {shape} (~{across:.3g} m across;
the study's {'sphere 22 mm; 6 x 13 mm bi-pyramid; 8 x 14 mm cube; 3 x 16 mm elongated'}{f', scaled by {k}' if reduced else ''}).
Side planes: {SIDE_PHYSICAL if physical_walls else SIDE_INNER}.
Outlet in the side wall: particles reaching a region at the wall just above
the hearth leave (gravity discharge; the study's outlet size is not given).
Layers of {layer_n} particles (the study: 1500), single particle type.
Profile (not given in the study; chosen): as the geometry study.
"""
    blocks = [
        table("scene", {"name": name + ("-reduced" if reduced else ""), "description": f"Case II pie slice, {shape}" + (", physical side walls" if physical_walls else "") + (", reduced" if reduced else ""), "seed": 11}),
        table("run", {"end_time": 40.0 if reduced else 200.0, "dt": round(0.25 * rayleigh(dm, 1000.0, 1e7, 0.5), 7) if reduced else None,
                      "dt_fraction": 0.2, "max_speed": 10.0, "impact_speed": 3.0}),
        table("contact", {"rolling": "epsd"}),
    ] + CASE2_MATERIALS
    if physical_walls:
        blocks.append(table("interactions", {"between": ["burden", "inner"], "restitution": 0.5, "static_friction": 0.6, "rolling_friction": 0.05}, True))
    tpl = {"name": "particle", "material": "burden", "shape": kind, "diameter": dm}
    if width:
        tpl["width"] = width
    blocks.append(table("templates", tpl, True))
    blocks.append(table("walls", {"name": "furnace", "kind": "profile", "mode": "pie_slice", "material": "wall", "points": FURNACE,
                                  "angle_deg": angle, "side_material": "inner", "tip_cut": tip}, True))
    blocks.append(table("walls", {"name": "hearth-bottom", "kind": "plane", "material": "wall", "point": [0, 0, 0], "normal": [0, 0, 1]}, True))
    n_layers = 8
    lay_h = 2.7 / n_layers
    total = vol_slice(0.0, 2.7) * 0.58 / vp
    for j in range(n_layers):
        z0, z1 = j * lay_h, (j + 1) * lay_h
        n = int(round({"spheres": 0.12, "bipyramid": 0.12, "cube": 0.07, "elongated": 0.05}[shape] * total * vol_slice(z0, z1) / vol_slice(0.0, 2.7)))
        blocks.append(table("insert", {"template": "particle", "method": "random", "count": n, "min": [0.0, -0.4, 1.3 * z0 + 0.6 * across],
                                       "max": [0.77, 0.4, 1.3 * z1], "tag": j}, True))
    # The outlet in the side wall: a band at the wall just above the hearth
    # that draws the burden at a set rate (bulk descent 0.05 m/s in the
    # belly reduced, 0.01 m/s full). An open removal region there took the
    # whole cross-section of the narrow slice and emptied the bed.
    belly = 0.5 * math.radians(angle) * (0.77 ** 2 - tip ** 2)
    rate = (0.05 if reduced else 0.01) * belly * 0.6
    # The pocket reaches from r = 0.20 m to the wall: starting at 0.40 m it
    # was 2-2.5 particles wide inside the bosh and the bed arched over it.
    blocks.append(table("sinks", {"name": "outlet", "kind": "ring", "r_in": 0.20, "r_out": 0.80, "z_min": 0.45, "z_max": 0.45 + 2.0 * across,
                                  "rate": round(rate, 7), "reason": "outlet", "start": 1.5}, True))
    # Charges are inserted on a lattice between release_z and the profile's
    # top (3.5 m), inside the slice, where a lattice level holds about four
    # sites: with release_z 3.0 m and a check every 0.02 s a charge found
    # room for about 2 of its particles (the column still held the last
    # charges), so every layer fell short. A 1.45 m column, a charge at most
    # every 0.5 s (the time a charge takes to fall out of the column) and a
    # zone across the width at the stock line (0.73 m) leave room for a
    # whole layer: with the zone to 0.56 m the elongated particles found 17
    # sites a charge and drained the bed faster than it was charged.
    blocks.append(table("charging", {"geometry": "ring", "stock_level": 2.0, "release_z": 2.05, "velocity": [0.0, 0.0, -0.5], "probe": [0.0, 0.5],
                                     "every": 0.5, "first_tag": n_layers}))
    blocks.append("[[charging.layers]]\ntemplate = \"particle\"\nzones = [%s]\n" % fmt({"r_min": tip, "r_max": 0.70, "count": layer_n}))
    # Shaft band under the stock line (2.0 m).
    # Radial bins from the cut tip, so a layer can fill them (the wall
    # curvature needs 80 % of the bins).
    blocks.append(furnace_observe(0.45, [1.65, 1.95], radial="cylindrical", average_from=15.0 if reduced else 50.0, r_min=tip))
    blocks.append(table("output", {"series_every": 0.5, "particles_every": 5.0 if reduced else 10.0, "checkpoint_every": 20000}))
    write(("reduced/" if reduced else "") + name + ".toml", header, blocks)


# ---------------------------------------------------------------------------
# Case I (4.3.1): lab-scale slots after Zhou et al. (2005), physical
# (Perspex) front and back walls.
def case1(variant, reduced):
    """variant: "ia", "ib-spheres", "ib-clumps", "ib-clumps-low-wall-friction", "ib-spheres-low-wall-friction"."""
    k = 2.0 if reduced else 1.0
    d = 0.01 * k
    depth = 0.05 * k if reduced else 0.05
    if variant == "ia":
        height, half = 0.925, 0.1375
        # Vertical throat (top 0.125 m), sloping shaft widening to a 0.19 m
        # half-width belly at 0.35 m, vertical down to the bottom (chosen).
        prof = [[0.19, 0.0], [0.19, 0.35], [half, 0.80], [half, height + 0.3]]
        g, rho, nu, e, mu, mur = 3e8, 2500.0, 0.172, 0.0001, 0.4, 0.1
        layer = 1000
    else:
        height, half = 1.025, 0.1375
        # The walls reach 0.3 m above the top so charged layers have room
        # to be released and fall onto the stock line.
        prof = [[half, 0.0], [half, height + 0.3]]
        g, rho, nu, e, mu, mur = 3e8, 2500.0, 0.172, 0.6, 0.4, 0.1
        # The study's clump run (its Figure 4.4 (b)) charges layers of 150
        # clumps alternating with layers of 750 spheres onto an initial
        # packing of spheres; its sphere run charges sphere layers only.
        layer = 750
    if reduced:
        # The study lowered the shear modulus itself to speed runs up (Case
        # II); here 10x for the reduced lab slots.
        g /= 10.0
    clumps = "clumps" in variant
    low = "low-wall" in variant
    mu_w = 0.1 if low else 0.4
    # Reduced: particles twice as large, the slot twice as deep; counts / 4.
    count0 = 17300 if variant != "ia" else 14000
    count = int(round(count0 / (k ** 2)))
    layer_n = int(round(layer / (k ** 2)))
    clump_n = int(round(150 / (k ** 2)))
    name = f"case-{variant}"
    top_fill = height - 0.1 - (0.125 if variant == "ia" else 0.0)
    # Case Ia charges "each time the bed surface reaches the end of the
    # vertical throat": its lower end, 0.80 m, so the bed's top always stands
    # in the throat. Case Ib: 0.1 m under the top.
    stock_line = 0.80 if variant == "ia" else top_fill
    # Case Ib: the study stopped when 1230 spheres (or their volume) had
    # left, 7 % of the bed; the outlets here draw that volume (scaled) over
    # 2.5 s.
    share = 1230.0 / 17300.0
    rate = share * (count0 / k ** 2) * sphere_volume(d) / 2.5 / 2.0
    if reduced:
        # Reduced: four times that rate, drawn over 3.5 s (5.6 times the
        # volume), so the few large particles' layers bend beyond their own
        # size.
        rate *= 4.0
    if variant == "ia":
        outlets = "A vertical throat, a sloping shaft (profile chosen: belly half-width 0.19 m); outlets: two gaps in the bottom next to the side walls,\nopen from the start (the study opened them after the fill; a gap cannot be closed here)."
        charge = (f"Initial packing {6 * int(0.42 * count / 6)} particles (the study: {count0}{', scaled ' + str(count) if reduced else ''}; charged layers top it up), layers of {layer_n}\n"
                  f"charged when the surface falls below {fmt(stock_line)} m, the lower end of the vertical throat.")
    else:
        end_time = 5.0 if reduced else 4.0
        drawn = 2.0 * rate * (end_time - 1.5)
        outlets = (f"Hearth below the outlet level; outlets {fmt(0.03 * k)} m high in both side walls{' (the study: 0.03 m)' if reduced else ''}, drawn as\n"
                   f"rate sinks reaching three clump widths ({fmt(0.048 * k)} m) into the bed, for spheres and clumps alike.")
        layers = (f"{layer_n} spheres a layer." if not clumps else
                  f"\n{clump_n} clumps (material glass-clumps: glass, named apart for the spin statistics) alternating with {layer_n} spheres,\n"
                  "as in the study (its clumps were charged between sphere layers onto a bed of spheres).")
        times = drawn / (share * count * sphere_volume(d))
        more = f", here {times:.1f} times that scaled, so the large particles' layers bend beyond\ntheir own size" if reduced else ""
        charge = (f"Initial packing {6 * int(0.41 * count / 6)} spheres (the study: {count0}{', scaled ' + str(count) if reduced else ''}; charged layers fill the rest\n"
                  f"of the slot before the outlets open at 1.5 s). Layers charged when the surface falls below {fmt(top_fill)} m:{chr(10) if not clumps else ''}{layers}\n"
                  f"The outlets draw {fmt(round(drawn, 6))} m3 of solid by the end ({int(round(drawn / sphere_volume(d)))} spheres' volume; the study stopped when 1230\n"
                  f"spheres had left{more}): clump and sphere runs compare at equal removed volume.")
    header = f"""
Case {'Ia' if variant == 'ia' else 'Ib'} (Adema 2014, 4.3.1, after Zhou et al. 2005){', reduced' if reduced else ''}: lab-scale slot with
physical front and back walls (Perspex), {'spheres' if not clumps else 'spheres and 8-sphere cubic clumps (' + fmt(0.016 * k) + ' m)'}{', particle-wall friction 0.1' if low else ''}.
Height {height} m, width {2 * half} m at the top, depth {depth} m{' (the study: 0.05 m)' if reduced else ''}.
{outlets}
Particles {d} m{' (the study: 0.01 m, scaled by 2)' if reduced else ''}, density {rho}, Poisson {nu}, shear modulus {g:g} Pa,
restitution {e}, static friction 0.4 (p-p) and {mu_w} (p-w), rolling friction {mur}.
{charge}
"""
    blocks = [
        table("scene", {"name": name + ("-reduced" if reduced else ""), "description": f"Case {'Ia' if variant == 'ia' else 'Ib'} lab slot, {variant}" + (", reduced" if reduced else ""), "seed": 5}),
        table("run", {"end_time": (5.0 if variant != "ia" else 12.0) if reduced else (4.5 if variant == "ia" else 4.0), "dt": round(0.25 * rayleigh(d, rho, g, nu), 8),
                      "dt_fraction": 0.25, "max_speed": 10.0, "impact_speed": 2.0}),
        table("contact", {"rolling": "epsd"}),
        table("materials", {"name": "glass", "density": rho, "shear_modulus": g, "poisson": nu}, True),
    ]
    if clumps:
        blocks.append(table("materials", {"name": "glass-clumps", "density": rho, "shear_modulus": g, "poisson": nu}, True))
    blocks += [
        table("materials", {"name": "perspex", "density": 1190.0, "shear_modulus": g, "poisson": nu}, True),
        table("interactions", {"between": ["glass", "glass"], "restitution": e, "static_friction": mu, "rolling_friction": mur}, True),
        table("interactions", {"between": ["glass", "perspex"], "restitution": e, "static_friction": mu_w, "rolling_friction": mur}, True),
    ]
    if clumps:
        blocks += [
            table("interactions", {"between": ["glass-clumps", "glass-clumps"], "restitution": e, "static_friction": mu, "rolling_friction": mur}, True),
            table("interactions", {"between": ["glass-clumps", "glass"], "restitution": e, "static_friction": mu, "rolling_friction": mur}, True),
            table("interactions", {"between": ["glass-clumps", "perspex"], "restitution": e, "static_friction": mu_w, "rolling_friction": mur}, True),
        ]
    blocks.append(table("interactions", {"between": ["perspex", "perspex"], "restitution": e, "static_friction": mu_w, "rolling_friction": mur}, True))
    blocks.append(table("templates", {"name": "particle", "material": "glass", "diameter": d}, True))
    if clumps:
        blocks.append(table("templates", {"name": "clump", "material": "glass-clumps", "shape": "cube8", "diameter": d, "width": 0.016 * k}, True))
    bottom = 0.0
    if variant == "ia":
        blocks.append(table("walls", {"name": "sides", "kind": "profile", "mode": "slot", "material": "perspex", "points": prof}, True))
        gap = 0.04 * k
        blocks.append(table("walls", {"name": "bottom", "kind": "rectangle", "material": "perspex", "origin": [-(0.19 - gap), -0.01, 0.0],
                                      "u": [2 * (0.19 - gap), 0.0, 0.0], "v": [0.0, depth + 0.02, 0.0]}, True))
        for s, nm in ((1, "outlet-right"), (-1, "outlet-left")):
            lo = [0.19 - gap - 0.05, -0.5, -0.5] if s > 0 else [-0.25, -0.5, -0.5]
            hi = [0.25, 0.5, -0.02] if s > 0 else [-(0.19 - gap) + 0.05, 0.5, -0.02]
            # Open from the start: a gap cannot be closed during the fill,
            # and with the sinks starting at 1 s a sphere that fell through
            # a gap first fell freely below the slot and stopped the run at
            # 1.01 s (runaway_speed).
            blocks.append(table("sinks", {"name": nm, "kind": "box", "min": lo, "max": hi, "reason": "outlet", "start": 0.0}, True))
    else:
        # Side walls; the 0.03 m outlets in them are sink regions just
        # inside the walls at z = 0.15-0.18 m (0.15-0.21 m reduced) that
        # draw at a set rate (an open hole: particles above fall into it). A
        # true gap between two wall rectangles jammed at three particle
        # diameters with these frictions. The regions reach three clump
        # widths into the bed, in the sphere runs too: reaching three sphere
        # diameters, the clumps arriving at the outlets arched over them and
        # the draw stopped (a reduced bed of clumps only, after 29 clumps;
        # the mixed bed's left outlet after 0.0032 of 0.0036 m3).
        zo0, zo1 = 0.15, 0.15 + 0.03 * k
        reach = 3.0 * 0.016 * k
        blocks.append(table("walls", {"name": "sides", "kind": "profile", "mode": "slot", "material": "perspex", "points": prof}, True))
        for s in (1, -1):
            lo = [half - reach, -0.5, zo0] if s > 0 else [-half - 0.1, -0.5, zo0]
            hi = [half + 0.1, 0.5, zo1] if s > 0 else [-half + reach, 0.5, zo1]
            blocks.append(table("sinks", {"name": f"outlet-{'right' if s > 0 else 'left'}", "kind": "box", "min": lo, "max": hi,
                                          "rate": round(rate, 8), "reason": "outlet", "start": 1.5}, True))
        blocks.append(table("walls", {"name": "bottom", "kind": "plane", "material": "perspex", "point": [0, 0, 0], "normal": [0, 0, 1]}, True))
    blocks.append(table("walls", {"name": "front", "kind": "plane", "material": "perspex", "point": [0, 0, 0], "normal": [0, 1, 0]}, True))
    blocks.append(table("walls", {"name": "back", "kind": "plane", "material": "perspex", "point": [0, depth, 0], "normal": [0, -1, 0]}, True))
    n_layers = 6
    stretch = min(1.2, (height - 0.01) / top_fill)
    for j in range(n_layers):
        z0 = top_fill * j / n_layers
        z1 = top_fill * (j + 1) / n_layers
        fill = 0.41 if variant != "ia" else 0.42
        blocks.append(table("insert", {"template": "particle", "method": "lattice", "count": int(fill * count / n_layers),
                                       "min": [-0.19 if variant == "ia" else -half, 0.0, stretch * z0 + 0.6 * d],
                                       "max": [0.19 if variant == "ia" else half, depth, stretch * z1], "tag": j}, True))
    level = stock_line
    blocks.append(table("charging", {"stock_level": level, "release_z": level + 0.05, "velocity": [0.0, 0.0, -0.3],
                                     "y": [0.0, depth], "probe": [0.0, 0.1], "first_tag": n_layers}))
    if clumps:
        blocks.append("[[charging.layers]]\ntemplate = \"clump\"\nzones = [%s]\n" % fmt({"r_min": 0.0, "r_max": half - 0.6 * d * 1.6, "count": clump_n}))
    blocks.append("[[charging.layers]]\ntemplate = \"particle\"\nzones = [%s]\n" % fmt({"r_min": 0.0, "r_max": half - 0.6 * d, "count": layer_n}))
    blocks.append(table("observe", {"radial": "abs_x", "r_max": half + (0.19 - half if variant == 'ia' else 0.0), "z_min": 0.2, "z_max": height, "nr": 6, "nz": 20,
                                    "profile_heights": [0.4, 0.6], "band": 0.05, "shaft": [0.5, 0.75], "average_from": 2.0, "every": 0.02}))
    blocks.append(table("output", {"series_every": 0.1, "particles_every": 1.0 if reduced else 2.0, "checkpoint_every": 20000}))
    write(("reduced/" if reduced else "") + name + ".toml", header, blocks)



# ---------------------------------------------------------------------------
# Case V (4.6): burden descent in the full-height EBF slot with wall
# accretions and lining wear, no gas. EBF profile (not given in the study;
# chosen from public descriptions, the same as Case III's): hearth bottom at
# z = 0, tuyeres at 0.8 m, hearth half-width 0.6 m, bosh to a 0.75 m belly at
# 1.8-2.3 m, shaft narrowing to 0.48 m at the stock line (6.4 m), throat to 6.8 m.
EBF = [[0.6, 0.0], [0.6, 1.1], [0.75, 1.8], [0.75, 2.3], [0.48, 6.4], [0.48, 6.8]]


def bump(points, z0, z1, depth):
    """The profile with a smooth accretion (depth > 0, inward) or wear
    (depth < 0, outward) between z0 and z1 [m]."""
    zs = sorted(set([p[1] for p in points] + [z0 + (z1 - z0) * j / 8 for j in range(9)]))
    out = []
    for z in zs:
        r = half_width(points, z)
        if z0 < z < z1:
            r -= depth * math.sin(PI * (z - z0) / (z1 - z0)) ** 2
        out.append([round(r, 5), round(z, 5)])
    return out


CASE5 = {
    "a": ("clean", None),
    "b": ("accretion-upper", (4.8, 5.5, 0.15)),
    "c": ("accretion-upper-large", (4.5, 5.7, 0.25)),
    "d": ("accretion-lower-long", (2.7, 4.0, 0.12)),
    "e": ("wear-upper", (4.6, 5.8, -0.10)),
}
# The initial fill (on each scene's profile, the narrower side where the
# sides differ): a coke bed of spheres up to CASE5_COKE_TOP (lattice), then
# pellet and coke layers of the charged counts up to CASE5_FILL_TOP
# (lattice; the insertion tests refuse sites above the profile's 6.8 m
# end); in the reduced scene (a) the coke bed settles to 3.0 m and the
# layers to a top at 4.25 m by 2.5 s, and charging tops the bed up to the
# stock line by about 12 s.
CASE5_COKE_TOP = 4.35
CASE5_FILL_TOP = 6.8
CASE5_RACEWAY_START = 2.0
CASE5_CHARGE_EVERY = 0.25


def lattice_boxes(points, z0, z1, rb, depth, margin=0.012):
    """Lattice [[insert]] boxes of three rows each, stacked from z0 up to at
    most z1, each as wide as the narrowest half-width of the slot over its
    height allows and holding whole rows of sites centred on x = 0 (so the
    left and right halves are filled alike). Returns (min, max, count) per box."""
    a = 2.0 * rb * 1.05
    ny = int((depth - 2.0 * rb) // a) + 1
    out = []
    z = z0
    while True:
        zt = z + 2.0 * rb + 2 * a + 1e-3
        if zt > z1:
            return out
        hw = min(half_width(points, z + (zt - z) * j / 20) for j in range(21)) - margin
        nx = int((2 * hw - 2.0 * rb) // a) + 1
        half = 0.5 * (2.0 * rb + (nx - 1) * a) + 1e-4
        out.append(([round(-half, 5), 0.0, round(z, 5)], [round(half, 5), depth, round(zt, 5)], nx * ny * 3))
        z = zt + 0.5 * (a - 2.0 * rb)


def layer_boxes(points, z0, z1, rb, depth, count, margin=0.012):
    """One layer of about `count` particles as lattice [[insert]] boxes from
    z0 up: the engine's cubic lattice, plus, where the periodic depth leaves
    a gap of more than one spacing between the last site and the first one's
    image, a second lattice offset by half a spacing in x and z, centred in
    that gap in y (a body-centred packing, 1.5-2 times as dense, so the
    layers settle less). Whole rows only, centred on x = 0. Returns the
    boxes (min, max, count) and the top of the layer, or None if it does
    not fit under z1."""
    a = 2.0 * rb * 1.05
    ny = int((depth - 2.0 * rb) // a) + 1
    gap = depth - (ny - 1) * a
    second = math.sqrt(2 * (0.5 * a) ** 2 + (0.5 * gap) ** 2) >= 2.0 * rb * 1.05
    hw_of = lambda zb, zt: min(half_width(points, zb + (zt - zb) * j / 20) for j in range(21)) - margin
    hw = hw_of(z0, z0 + 2 * rb + 4 * a)
    nx = int((2 * hw - 2.0 * rb) // a) + 1
    per_row = nx * ny + ((nx - 1) if second else 0)
    rows = max(1, int(round(count / per_row)))
    zt = z0 + 2.0 * rb + (rows - 1) * a + (0.5 * a if second else 0.0) + 1e-3
    if zt > z1:
        return None
    hw = hw_of(z0, zt)
    nx = int((2 * hw - 2.0 * rb) // a) + 1
    half = 0.5 * (2.0 * rb + (nx - 1) * a) + 1e-4
    zp = z0 + 2.0 * rb + (rows - 1) * a + 1e-3
    boxes = [([round(-half, 5), 0.0, round(z0, 5)], [round(half, 5), depth, round(zp, 5)], nx * ny * rows)]
    if second and nx > 1:
        ys = rb + (ny - 1) * a + 0.5 * gap
        h2 = half - 0.5 * a
        boxes.append(([round(-h2, 5), round(ys - rb - 1e-4, 5), round(z0 + 0.5 * a, 5)],
                      [round(h2, 5), round(ys + rb + 1e-4, 5), round(zp + 0.5 * a, 5)], (nx - 1) * rows))
    return boxes, zt


def case5(key, reduced):
    k = 3.0 if reduced else 1.0
    label, acc = CASE5[key]
    dp = 0.02 * k
    depth = 0.12 * (1.5 if reduced else 1.0)
    # Even counts: charging splits a zone's count between the two sides of
    # the slot and gives the odd one to +x (101 / 27 gave the right side 2 %
    # more pellets and 8 % more coke).
    pel_layer = 2 * int(round(1820 * (depth / 0.12) / k ** 3 / 2))
    coke_layer = 2 * int(round(490 * (depth / 0.12) / k ** 3 / 2))
    shrink = [0.0159, 0.0126, 0.0100, 0.0079]
    name = f"case-v-{key}-{label}"
    # Initial coke bed: spheres of the coke, of about the pyramid's volume,
    # sized so that whole lattice rows fit the periodic depth (a lattice of
    # pyramids holds one per 2.1 bounding radii, 15 % solid in the reduced
    # slot, and settles to a quarter of its height: it cannot reach the
    # cohesive zone).
    wc = 0.036 * k
    a_pyr = wc - dp
    v_pyr = 4 * sphere_volume(dp) - 6 * PI * (2 * dp + a_pyr) * (dp - a_pyr) ** 2 / 12.0
    d_eq = (6.0 * v_pyr / PI) ** (1.0 / 3.0)
    n_y = math.ceil(depth / (1.05 * d_eq))
    d_bed = round(depth / (1.05 * n_y), 5)
    rb_pyr = a_pyr * math.sqrt(6.0) / 4.0 + 0.5 * dp
    header = f"""
Case V (Adema 2014, 4.6){', reduced' if reduced else ''}: burden descent in the full-height EBF slot (6.8 m),
{label.replace('-', ' ')}{f' on the left wall between z = {acc[0]} and {acc[1]} m, {abs(acc[2])} m deep' if acc else ''}; no gas.
Slot depth {depth} m, periodic. Coke: 4-sphere pyramids {0.036 * k:.3g} m wide; pellets {dp:.3g} m
{'(the study: 0.036 m and 0.02 m, scaled by 3)' if reduced else ''}, shrinking in four steps (each halving the volume) on
lines of an inverted-V cohesive zone and removed at the fifth; coke leaves at the raceways.
Layers: {pel_layer} pellets, {coke_layer} coke clumps (the study: 1820 and 490 in a 0.12 m slot).
Profile (not given in the study; chosen, as Case III): hearth half-width 0.6 m, tuyeres at 0.8 m,
belly 0.75 m at 1.8-2.3 m, shaft to 0.48 m at the 6.4 m stock line.
Initial fill (chosen; the cohesive zone acts from t = 0, so the bed must cover it before pellets
reach it): a coke bed of {d_bed:.3g} m coke spheres (tag 0; about the pyramids' volume, which do not
pack densely enough on a lattice) on a lattice up to {CASE5_COKE_TOP} m, settling to about 3.0 m, the
top of the cohesive zone; then alternating pellet and pyramid layers of the charged counts
(tags 1, 2, ...) on a lattice up to {CASE5_FILL_TOP} m, settling to about 4.25 m; charging (checked every
{CASE5_CHARGE_EVERY} s, so that each layer lands before the next) tops the bed up to the stock line
(reduced: by about 12 s).
Raceways from {CASE5_RACEWAY_START} s, after the fill has settled.
"""
    blocks = [
        table("scene", {"name": name + ("-reduced" if reduced else ""), "description": f"Case V EBF slot, {label}" + (", reduced" if reduced else ""), "seed": 13}),
        table("run", {"end_time": 30.0 if reduced else 400.0, "dt": round(0.25 * rayleigh(0.0079 * k, 4000.0, 1e7, 0.35), 7) if reduced else None,
                      "dt_fraction": 0.2, "max_speed": 10.0, "impact_speed": 3.0}),
        table("contact", {"rolling": "epsd"}),
        table("materials", {"name": "coke", "density": 1000.0, "shear_modulus": 1e7, "poisson": 0.35}, True),
        table("materials", {"name": "pellet", "density": 4000.0, "shear_modulus": 1e7, "poisson": 0.35}, True),
        table("materials", {"name": "wall", "density": 7800.0, "shear_modulus": 1e7, "poisson": 0.35}, True),
        table("interactions", {"between": ["coke", "*"], "restitution": 0.5, "static_friction": 0.76, "rolling_friction": 0.05}, True),
        table("interactions", {"between": ["pellet", "*"], "restitution": 0.5, "static_friction": 1.0, "rolling_friction": 0.05}, True),
        table("interactions", {"between": ["pellet", "coke"], "restitution": 0.5, "static_friction": 0.88, "rolling_friction": 0.05}, True),
        table("interactions", {"between": ["wall", "wall"], "restitution": 0.5, "static_friction": 0.76, "rolling_friction": 0.05}, True),
        table("templates", {"name": "coke", "material": "coke", "shape": "pyramid4", "diameter": dp, "width": wc}, True),
        table("templates", {"name": "pellet", "material": "pellet", "diameter": dp}, True),
        table("templates", {"name": "coke-bed", "material": "coke", "diameter": d_bed}, True),
    ]
    wall = {"name": "furnace", "kind": "profile", "mode": "slot", "material": "wall", "points": EBF}
    if acc:
        wall["points_left"] = bump(EBF, *acc)
    blocks.append(table("walls", wall, True))
    blocks.append(table("walls", {"name": "hearth-bottom", "kind": "plane", "material": "wall", "point": [0, 0, 0], "normal": [0, 0, 1]}, True))
    blocks.append(table("periodic", {"y": [0.0, depth]}))
    # The fill is computed on the clean profile and, where an accretion
    # narrows the left side, on the narrower of the two sides.
    prof = [[min(half_width(EBF, z), half_width(wall.get("points_left", EBF), z)), z] for z in
            sorted(set(p[1] for p in EBF + wall.get("points_left", EBF)))]
    sc = k / 3.0
    for lo, hi, n in lattice_boxes(prof, 0.005, CASE5_COKE_TOP, 0.5 * d_bed, depth):
        blocks.append(table("insert", {"template": "coke-bed", "method": "lattice", "count": n, "min": lo, "max": hi, "tag": 0}, True))
    tag = 1
    # Alternating layers of the charged counts, one tag each.
    z0 = CASE5_COKE_TOP + 0.01
    while True:
        tpl, rb, cnt = ("pellet", 0.5 * dp, pel_layer) if tag % 2 == 1 else ("coke", rb_pyr, coke_layer)
        got = layer_boxes(prof, z0, CASE5_FILL_TOP, rb, depth, cnt)
        if not got:
            break
        for lo, hi, n in got[0]:
            blocks.append(table("insert", {"template": tpl, "method": "lattice", "count": n, "min": lo, "max": hi, "tag": tag}, True))
        z0 = got[1] + 0.005
        tag += 1
    # Layers above come from charging.
    for s in (1, -1):
        lo = [0.35, -1.0, 0.8] if s > 0 else [-0.61, -1.0, 0.8]
        hi = [0.61, 1.0, 1.15] if s > 0 else [-0.35, 1.0, 1.15]
        # Raceways: coke at a rate that descends the belly (1.5 m wide) by
        # ~2 cm/s (reduced: 5 cm/s) in coke alone, at 0.55 solid; half each.
        # (This was 0.75 m wide, half the belly, so half the rate: a 1.2 cm/s
        # descent of the reduced bed below the cohesive zone.)
        rate = (0.05 if reduced else 0.02) * 1.5 * depth * 0.55 * 0.5
        blocks.append(table("sinks", {"name": "raceway-right" if s > 0 else "raceway-left", "kind": "box", "min": lo, "max": hi,
                                      "materials": ["coke"], "rate": rate, "reason": "raceway", "start": CASE5_RACEWAY_START}, True))
    # Inverted V: top 3.4 m under the stock line at the axis, root 0.95 m
    # lower at the wall, 0.3 m thick: five lines 0.075 m apart.
    top = 6.4 - 3.4
    lines = [[[0.0, round(top - 0.075 * j, 4)], [0.7, round(top - 0.95 - 0.075 * j, 4)]] for j in range(5)]
    blocks.append("[cohesive_zone]\nmaterial = \"pellet\"\nlines = [\n%s\n]\ndiameters = %s\n" % (
        ",\n".join("  " + fmt(l) for l in lines), fmt([round(x * k, 5) for x in shrink])))
    # Released from 6.24 m: a coke layer needs five lattice levels of three
    # pyramids a side (0.125 m apart), and sites above the profile's end
    # (6.8 m) are refused; from 6.3 m only four fitted and every coke layer
    # was 24 pyramids instead of 27.
    blocks.append(table("charging", {"stock_level": 6.2, "release_z": 6.24, "velocity": [0.0, 0.0, -0.5], "probe": [0.0, 0.4],
                                     "every": CASE5_CHARGE_EVERY, "first_tag": tag}))
    # Zones a whole number of lattice spacings wide: the charging lattice
    # starts at r_min on the right and at -r_max on the left, so with
    # 0.12-0.45 / 0-0.45 the left side's sites lay 0.02 m (pellets) and
    # 0.08 m (coke, three pyramids a level) further out than the right's.
    def zone(r0, r1, rb):
        a = 2.1 * rb
        return round(r0 + 2 * rb + math.floor((r1 - r0 - 2 * rb) / a) * a + 1e-4, 4)
    blocks.append("[[charging.layers]]\ntemplate = \"pellet\"\nzones = [%s]\n" % fmt({"r_min": 0.12, "r_max": zone(0.12, 0.45, 0.5 * dp), "count": pel_layer}))
    blocks.append("[[charging.layers]]\ntemplate = \"coke\"\nzones = [%s]\n" % fmt({"r_min": 0.0, "r_max": zone(0.0, 0.45, rb_pyr), "count": coke_layer}))
    blocks.append(table("observe", {"radial": "abs_x", "r_max": 0.75, "z_min": 1.15, "z_max": 6.8, "nr": 10, "nz": 38,
                                    "profile_heights": [3.5, 4.5, 5.5], "band": 0.1, "shaft": [4.0, 6.0], "ore": "pellet",
                                    "average_from": 12.0 if reduced else 80.0, "every": 0.05, "hearth": [0.0, 0.8]}))
    blocks.append(table("output", {"series_every": 0.5, "particles_every": 2.5 if reduced else 10.0, "checkpoint_every": 20000}))
    write(("reduced/" if reduced else "") + name + ".toml", header, blocks)


if __name__ == "__main__":
    for reduced in (False, True):
        for key in "abcde":
            geometry_case(key, reduced)
        for shape in SHAPES:
            case2(shape, False, reduced)
        case2("spheres", True, reduced)
        for v in ("ia", "ib-spheres", "ib-clumps", "ib-spheres-low-wall-friction", "ib-clumps-low-wall-friction"):
            case1(v, reduced)
        for key in CASE5:
            case5(key, reduced)
