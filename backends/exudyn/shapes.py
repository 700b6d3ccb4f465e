"""Mode shapes of the ``exudyn`` backend at the common stations of :func:`flexchaos.results.shape_stations`.

Each station is evaluated with the ANCF cable's cubic Hermite interpolation of the nodal
position and slope displacements (``NodePoint2DSlope1``: [x, y, x′, y′]). Members of a motor's
hub (rigid members) do not deform with the motors locked."""

from __future__ import annotations

import numpy as np

from ...models.schema import parse_point
from ...results import shape_stations


def station_shapes(model, sysm, vec):
    """(ux, uy), each (n_stations, n_modes), for ODE2 eigenvectors ``vec`` (n_ode2 × n_modes)."""
    vec = np.asarray(vec, float)
    st = shape_stations(model)
    ux, uy = np.zeros((len(st), vec.shape[1])), np.zeros((len(st), vec.shape[1]))
    ltg = {}
    for i, (member, s) in enumerate(st):
        nodes = dict((round(sn, 12), n) for sn, n in sysm.member_nodes.get(member, []))
        for sa, sb, _, le in sysm.member_elements.get(member, []):
            if sa - 1e-12 <= s <= sb + 1e-12:
                break
        else:
            continue                                                # a rigid member (hub body)
        q = []
        for sn in (sa, sb):
            n = nodes[round(sn, 12)]
            if n not in ltg:
                ltg[n] = np.asarray(sysm.mbs.systemData.GetNodeLTGODE2(n))
            q.append(vec[ltg[n]])                                   # (4, n_modes)
        x = (s - sa) / (sb - sa)
        S = (1 - 3 * x**2 + 2 * x**3, le * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3, le * (-x**2 + x**3))
        u = S[0] * q[0][:2] + S[1] * q[0][2:] + S[2] * q[1][:2] + S[3] * q[1][2:]
        ux[i], uy[i] = u[0], u[1]
    return ux, uy


def station_positions(model, sysm, q) -> np.ndarray:
    """Plane positions (n_stations × 2) of the material points at the common stations for the
    ODE2 coordinates ``q`` (displacements from the reference, the rigid pose at t = 0): the
    cable's Hermite interpolation of the nodal positions and slopes. Points of rigid members
    (a motor's hub body, or a rigid body of their own) are placed on that body's frame."""
    q = np.asarray(q, float)
    sd, mbs = sysm.mbs.systemData, sysm.mbs
    out = np.zeros((len(shape_stations(model)), 2))
    coords = {}

    def node(n):
        if n not in coords:
            ref = np.asarray(mbs.GetNodeParameter(n, "referenceCoordinates"), float)
            coords[n] = ref + q[np.asarray(sd.GetNodeLTGODE2(n))]
        return coords[n]

    hubs = {}
    for j in model.linkage.joints:
        if j.type == "motor":
            member, s0 = parse_point(j.a)
            hubs.setdefault(member, (sysm.hub_nodes[j.name], s0))
    for i, (member, s) in enumerate(shape_stations(model)):
        if member in sysm.rigid_bodies:            # an unclamped rigid member: its body's frame
            n, _, xc = sysm.rigid_bodies[member]
            x, y, phi = node(n)
            r = s * model.member(member).length - xc
            out[i] = (x + r * np.cos(phi), y + r * np.sin(phi))
            continue
        if not sysm.member_elements.get(member):
            n, s0 = hubs[member]
            x, y, phi = node(n)
            r = (s - s0) * model.member(member).length
            out[i] = (x + r * np.cos(phi), y + r * np.sin(phi))
            continue
        nodes = dict((round(sn, 12), n) for sn, n in sysm.member_nodes[member])
        sa, sb, _, le = next(e for e in sysm.member_elements[member] if e[0] - 1e-12 <= s <= e[1] + 1e-12)
        a, b = node(nodes[round(sa, 12)]), node(nodes[round(sb, 12)])
        x = (s - sa) / (sb - sa)
        S = (1 - 3 * x**2 + 2 * x**3, le * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3, le * (-x**2 + x**3))
        out[i] = S[0] * a[:2] + S[1] * a[2:] + S[2] * b[:2] + S[3] * b[2:]
    return out
