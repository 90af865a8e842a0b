"""A soft task object: a MuJoCo flex (``flexcomp``, volumetric, ``dof="radial"``) around a light rigid core.

Why this construction
- The core is a free body named ``object`` (the name the shared world's `object_pose`/`set_object_pose` use),
  so the object is placed, knocked over and tracked like the rigid task objects.
- ``dof="radial"`` gives every flex vertex a single slide joint along the ray from the core's centre: 3-4x
  fewer degrees of freedom than free vertices, and the state of the skin *is* its deformation — a vertex's
  joint position is how far (m) it has been pushed in (negative) or pulled out. That makes the damage measure
  of a squeezed fruit or a smashed dough a direct read-out.
- The skin's elasticity is MuJoCo's finite-element flex elasticity (Young's modulus, Poisson ratio, damping).
- Element counts are small (4x4x4 grid for a fruit, 4x4x5 for a dough: 57 / 69 vertices), so one arm plus one
  soft object simulates faster than real time on one CPU core (benchmarks/deformable.py measures it).

Contacts of a flex have ``geom = -1`` on the flex side; `soft_contact_force` handles them (the world's
`contact_force_between` maps geom ids to bodies, so it cannot tell a flex contact apart).
"""

from __future__ import annotations

import numpy as np

from factr_api.types import ObjectVariant

OBJECT = "object"
CORE_GEOM = "object_geom"
FLEX = "soft/skin"  # flexcomp name after the attach prefix
YOUNG_NUMERIC = "soft/young"  # the compiled skin's Young's modulus, kept in the model
CORE_MASS_FRACTION = 0.2  # of the variant's mass; the rest is spread over the skin's vertices
VERTEX_RADIUS = 0.003  # m, collision radius of each flex vertex (and elements)

# grid counts per shape (x, y, z); the cylinder's axis is its local z
COUNTS = {"sphere": (3, 3, 3), "ellipsoid": (3, 3, 3), "cylinder": (3, 3, 5)}


def half_extents(variant) -> np.ndarray:
    """Outer half-extents (m) of the object in its own frame."""
    s = variant.size
    if variant.shape == "sphere":
        return np.array([s[0]] * 3, float)
    if variant.shape == "cylinder":
        return np.array([s[0], s[0], s[1]], float)
    return np.array(s[:3], float)


def _projection_ratio(count: int, dims: int) -> float:
    """flexcomp projects a `count`-point grid onto the ellipsoid/cylinder; with an even count no vertex lies on an
    axis, so the outermost vertex along an axis sits at this fraction of the nominal half-size."""
    if count % 2:
        return 1.0
    a = (count - 1) / 2.0
    return a / np.sqrt(a * a + (dims - 1) * 0.25)


def use_flex_integrator(spec) -> None:
    """MuJoCo 4 no longer integrates flex elasticity under implicit/implicitfast (the scene's default); its
    `discrete` integrator treats the skin's stiffness implicitly, so the soft tasks' scenes switch to it."""
    import mujoco

    spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE


def soft_variant(name, shape, size, rgba, mass, friction, young, damage_strain) -> ObjectVariant:
    return ObjectVariant(name, shape, size, rgba, mass=mass, friction=friction,
                         extra={"young": young, "damage_strain": damage_strain})


def flexcomp_xml(variant, young: float, poisson: float, damping: float) -> str:
    counts = COUNTS[variant.shape]
    ext = half_extents(variant) - VERTEX_RADIUS
    if variant.shape == "cylinder":
        typ = "cylinder"
        radial = ext[0] / _projection_ratio(counts[0], 2)
        spacing = [2 * radial / (counts[0] - 1)] * 2 + [2 * ext[2] / (counts[2] - 1)]
    else:
        typ = "ellipsoid"
        spacing = [2 * e / _projection_ratio(c, 3) / (c - 1) for e, c in zip(ext, counts)]
    rgba = " ".join(f"{c:.4g}" for c in variant.rgba)
    mass = variant.mass * (1 - CORE_MASS_FRACTION)
    return f"""<mujoco><worldbody><body name="skin_frame">
  <flexcomp name="skin" type="{typ}" count="{' '.join(map(str, counts))}"
            spacing="{' '.join(f'{s:.6g}' for s in spacing)}" dim="3" radius="{VERTEX_RADIUS}" rgba="{rgba}"
            mass="{mass:.6g}" dof="radial">
    <elasticity young="{young:.6g}" poisson="{poisson:.4g}" damping="{damping:.4g}"/>
    <contact selfcollide="none" condim="4" friction="{variant.friction:.4g} 0.005 0.0001" solref="0.004 1"/>
  </flexcomp>
</body></worldbody></mujoco>"""


def add_soft_object(spec, variant, young: float, poisson: float = 0.3, damping: float = 0.002,
                    pos=(0.5, 0.0, 0.2)) -> None:
    """A free core body ``object`` holding the flex skin of `variant`'s shape, size, colour, mass, friction."""
    import mujoco

    body = spec.worldbody.add_body(name=OBJECT, pos=list(pos))
    body.add_freejoint(name="object_free")
    r = float(min(half_extents(variant))) * 0.3
    # The core carries part of the mass and never collides: the skin is what touches the world.
    body.add_geom(name=CORE_GEOM, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0],
                  mass=variant.mass * CORE_MASS_FRACTION, rgba=list(variant.rgba), contype=0, conaffinity=0,
                  group=3)
    child = mujoco.MjSpec.from_string(flexcomp_xml(variant, young, poisson, damping))
    body.add_frame().attach_body(child.body("skin_frame"), "soft/", "")
    spec.add_numeric(name=YOUNG_NUMERIC, data=[young], size=1)


def flex_id(world) -> int:
    import mujoco

    return mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_FLEX, FLEX)


def vertex_joints(world) -> tuple[np.ndarray, np.ndarray]:
    """(qpos addresses, dof addresses) of the skin's radial vertex joints."""
    m = world.model
    f = flex_id(world)
    start, n = m.flex_vertadr[f], m.flex_vertnum[f]
    bodies = m.flex_vertbodyid[start:start + n]
    jnts = [m.body_jntadr[b] for b in bodies if m.body_jntnum[b] > 0]
    return np.array([m.jnt_qposadr[j] for j in jnts]), np.array([m.jnt_dofadr[j] for j in jnts])


def skin_young(world) -> float:
    """Young's modulus (Pa) the compiled skin holds now (kept in the model as the numeric ``soft/young``)."""
    return float(world.model.numeric(YOUNG_NUMERIC).data[0])


def set_skin_young(world, young: float) -> None:
    """Give the compiled skin another Young's modulus in place. The element stiffness is linear in it (at a
    fixed Poisson ratio), so a variant of the same geometry but another softness needs no recompile — the shared
    world recompiles only for another shape, size or texture."""
    m = world.model
    f = flex_id(world)
    start = m.flex_stiffnessadr[f]
    stop = m.flex_stiffnessadr[f + 1] if f + 1 < m.nflex else len(m.flex_stiffness)
    m.flex_stiffness[start:stop] *= young / skin_young(world)
    m.numeric(YOUNG_NUMERIC).data[0] = young


def apply_soft_physics(world, variant, young: float) -> None:
    """Mass (core + skin vertices), friction, colour and softness of the compiled soft object, set in place."""
    m = world.model
    f = flex_id(world)
    core = m.body(OBJECT).id
    m.body_mass[core] = variant.mass * CORE_MASS_FRACTION
    start, n = m.flex_vertadr[f], m.flex_vertnum[f]
    bodies = m.flex_vertbodyid[start:start + n]
    per_vertex = variant.mass * (1 - CORE_MASS_FRACTION) / len(bodies)
    for b in bodies:
        if m.body_mass[b] > 0:
            m.body_inertia[b] *= per_vertex / m.body_mass[b]
        m.body_mass[b] = per_vertex
    m.flex_friction[f, 0] = variant.friction
    m.flex_rgba[f] = variant.rgba
    if young != skin_young(world):
        set_skin_young(world, young)


def compression(world) -> float:
    """Deepest inward displacement of any skin vertex from its rest position, m (0 when undeformed)."""
    qadr, _ = vertex_joints(world)
    q = world.data.qpos[qadr]
    return float(max(0.0, -q.min())) if len(q) else 0.0


def soft_contact_force(world, bodies) -> float:
    """Summed normal force (N) of the contacts between the soft object (its skin or core) and `bodies`
    (names, ids or ArmHandles, as `world.body_ids` takes)."""
    import mujoco

    m, d = world.model, world.data
    f = flex_id(world)
    others = world.body_ids(bodies)
    core = m.body(OBJECT).id
    total, wrench = 0.0, np.zeros(6)
    for i in range(d.ncon):
        con = d.contact[i]
        sides = []
        for k in range(2):
            if con.flex[k] >= 0:
                sides.append("soft" if con.flex[k] == f else None)
            else:
                b = m.geom_bodyid[con.geom[k]]
                sides.append("soft" if b == core else ("other" if b in others else None))
        if sorted(s or "" for s in sides) == ["other", "soft"]:
            mujoco.mj_contactForce(m, d, i, wrench)
            total += abs(wrench[0])
    return total


def soft_body_speed(world) -> tuple[float, float]:
    """Linear (m/s) and angular (rad/s) speed of the core."""
    m, d = world.model, world.data
    adr = m.jnt_dofadr[m.body(OBJECT).jntadr[0]]
    v = d.qvel[adr:adr + 6]
    return float(np.linalg.norm(v[:3])), float(np.linalg.norm(v[3:]))


def lowest_point(world) -> float:
    """z (m) of the lowest skin vertex surface."""
    f = flex_id(world)
    m = world.model
    start, n = m.flex_vertadr[f], m.flex_vertnum[f]
    return float(world.data.flexvert_xpos[start:start + n, 2].min() - VERTEX_RADIUS)


def quat_mul(a, b) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _quat_between(a, b) -> np.ndarray:
    """Unit quaternion (wxyz) of the shortest rotation taking unit vector `a` onto unit vector `b`."""
    axis = np.cross(a, b)
    c = float(np.dot(a, b))
    if np.linalg.norm(axis) < 1e-9:
        return np.array([1.0, 0, 0, 0]) if c > 0 else np.array([0.0, 1.0, 0, 0])
    q = np.array([1.0 + c, *axis])
    return q / np.linalg.norm(q)


def resting_pose(world) -> tuple[np.ndarray, float]:
    """(quat wxyz, height of the core above the table) that set the soft object down on the most stable facet of
    its coarse skin (the hull facet nearest the centre): placed on a single vertex it would topple and roll off.
    Call with the skin at rest and the core unrotated (right after `world.reset_state`)."""
    from scipy.spatial import ConvexHull

    m, d = world.model, world.data
    f = flex_id(world)
    start, n = m.flex_vertadr[f], m.flex_vertnum[f]
    local = d.flexvert_xpos[start:start + n] - d.body(OBJECT).xpos
    hull = ConvexHull(local)
    # hull.equations rows: outward normal (unit) and offset; the facet distance from the centre is -offset
    k = int(np.argmin(-hull.equations[:, 3]))
    normal, dist = hull.equations[k, :3], float(-hull.equations[k, 3])
    return _quat_between(normal, np.array([0.0, 0.0, -1.0])), dist + VERTEX_RADIUS
