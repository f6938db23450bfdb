"""Pieces of SDFormat text shared by the model generators (no Drake import).

Numbers are written as the shortest text that reads back as exactly the same double, so
that a generated file is a pure function of its inputs.
"""

from __future__ import annotations

__all__ = [
    "box_inertia",
    "cylinder_inertia",
    "inertial_xml",
    "num",
    "proximity_xml",
    "vec",
]


def num(v: float) -> str:
    """``v`` as the shortest text that reads back as exactly ``v`` (integers bare)."""
    v = float(v)
    if v == 0.0:
        return "0"
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return repr(v)  # shortest text that reads back as exactly v


def vec(*vals: float) -> str:
    """Numbers separated by spaces (an SDFormat vector or pose)."""
    return " ".join(num(v) for v in vals)


def box_inertia(m: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    """Principal moments (kg·m²) of a solid box of mass ``m`` (kg) and sides (m)."""
    return (m * (sy**2 + sz**2) / 12, m * (sx**2 + sz**2) / 12, m * (sx**2 + sy**2) / 12)


def cylinder_inertia(m: float, r: float, length: float) -> tuple[float, float, float]:
    """Principal moments of a solid cylinder with its axis along z."""
    t = m * (3 * r * r + length * length) / 12
    return (t, t, m * r * r / 2)


def inertial_xml(m: float, pose: str, moments: tuple[float, float, float], ixy: float = 0.0) -> str:
    """A link's ``<inertial>``: mass ``m`` (kg) at ``pose`` (the frame of the moments),
    principal ``moments`` (ixx, iyy, izz, kg·m²) and the product ``ixy`` (kg·m², the tensor's
    element, minus ∫xy dm)."""
    ixx, iyy, izz = moments
    return (
        "      <inertial>\n"
        f"        <pose>{pose}</pose>\n"
        f"        <mass>{num(m)}</mass>\n"
        "        <inertia>\n"
        f"          <ixx>{num(ixx)}</ixx><ixy>{num(ixy)}</ixy><ixz>0</ixz>\n"
        f"          <iyy>{num(iyy)}</iyy><iyz>0</iyz><izz>{num(izz)}</izz>\n"
        "        </inertia>\n"
        "      </inertial>\n"
    )


def proximity_xml(
    compliant: bool,
    modulus: float,
    hint: float,
    tau: float,
    hc: float,
    mu: float,
    margin: float = 0.0,
) -> str:
    """The body of ``<drake:proximity_properties>``: compliant (``modulus`` Pa, resolution
    ``hint`` m) or rigid hydroelastic, relaxation time ``tau`` (s), Hunt-Crossley ``hc``
    (s/m), friction ``mu`` static and dynamic, and a hydroelastic ``margin`` (m) where it
    is > 0."""
    ind = "          "
    out = ""
    if compliant:
        out += f"{ind}<drake:compliant_hydroelastic/>\n"
        out += f"{ind}<drake:hydroelastic_modulus>{num(modulus)}</drake:hydroelastic_modulus>\n"
        out += f"{ind}<drake:mesh_resolution_hint>{num(hint)}</drake:mesh_resolution_hint>\n"
    else:
        out += f"{ind}<drake:rigid_hydroelastic/>\n"
    if margin > 0.0:
        out += f"{ind}<drake:hydroelastic_margin>{num(margin)}</drake:hydroelastic_margin>\n"
    out += f"{ind}<drake:relaxation_time>{num(tau)}</drake:relaxation_time>\n"
    out += f"{ind}<drake:hunt_crossley_dissipation>{num(hc)}</drake:hunt_crossley_dissipation>\n"
    out += f"{ind}<drake:mu_dynamic>{num(mu)}</drake:mu_dynamic>\n"
    out += f"{ind}<drake:mu_static>{num(mu)}</drake:mu_static>\n"
    return out
