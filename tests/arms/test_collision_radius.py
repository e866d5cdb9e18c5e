"""A link's radius from the URDF's collision geometry (:func:`p3rlib.arms.urdf.collision_radius`).

Oracles, none of them the module's own arithmetic:

* the Panda of example-robot-data: its forearm link's collision mesh (``link4.stl``)
  read here with a few lines of numpy (a binary STL is a header, a count and 50-byte
  triangles), placed by Pinocchio's own frame placement of ``panda_link4``, and its
  largest distance from the segment elbow-wrist; and ``panda_collision.urdf``, whose
  link 4 is a cylinder and two spheres of radius 0.09 m at 0.06 m either side of the
  elbow along its axis (read
  with the standard library's XML parser): 0.06 + 0.09 m;
* small URDFs written here, each one shape on a link whose segment runs along z
  from (0, 0, 0) to (0, 0, 1): the radius worked out by hand for a sphere, a box,
  a cylinder along the segment (inside its length and beyond its end) and a
  cylinder across it (an upper bound within the documented sampling gap).

Pinocchio is in environment.txt (the ``[robots]`` extra): these tests do not skip.
"""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from p3rlib.arms.catalog import panda_arm
from p3rlib.arms.robots import urdf_path
from p3rlib.arms.urdf import arm_from_urdf, collision_radius, collision_shapes, urdf_arm

TOL = 1e-12


def _segment_distance(p, a, b):
    """Distance of the points ``p`` (m, 3) from the segment ``a b``, written out here."""
    ab = b - a
    t = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def _stl_vertices(path):
    """The vertices of a binary STL file (80-byte header, uint32 count, 50-byte records)."""
    raw = path.read_bytes()
    n = int(np.frombuffer(raw[80:84], dtype="<u4")[0])
    rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    tri = np.frombuffer(raw[84:84 + 50 * n], dtype=rec)
    assert len(tri) == n and len(raw) == 84 + 50 * n  # really a binary STL
    return tri["v"].reshape(-1, 3).astype(float)


def test_panda_forearm_mesh_radius_is_the_farthest_vertex():
    arm = urdf_arm("panda")
    path = urdf_path("panda")
    root = ET.parse(path).getroot()
    link4 = root.find("link[@name='panda_link4']")
    mesh = link4.find("collision/geometry/mesh").get("filename")
    assert link4.find("collision/origin") is None  # the mesh sits at the link's frame
    stl = path.parents[1] / "meshes" / "collision" / mesh.rsplit("/", 1)[-1]
    v = _stl_vertices(stl)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    T = data.oMf[model.getFrameId("panda_link4", pin.FrameType.BODY)].homogeneous
    world = v @ T[:3, :3].T + T[:3, 3]  # panda_link0 is the URDF's root: the arm's frame
    a, b = (np.asarray(arm.points[p].home) for p in ("elbow", "wrist"))
    expected = float(_segment_distance(world, a, b).max())
    got = collision_radius(arm, ("elbow", "wrist"))
    assert abs(got - expected) < TOL
    assert 0.05 < got < 0.2  # a housing of some centimetres, not a unit mistake


def test_panda_collision_urdf_primitives():
    path = urdf_path("panda").with_name("panda_collision.urdf")
    arm = arm_from_urdf(path, "panda_link0", "panda_link8",
                        points={"elbow": "panda_link4", "wrist": "panda_link6"})
    link4 = ET.parse(path).getroot().find("link[@name='panda_link4']")
    spheres = [(c.find("origin").get("xyz"), float(c.find("geometry/sphere").get("radius")))
               for c in link4.findall("collision") if c.find("geometry/sphere") is not None]
    offsets = sorted(abs(float(xyz.split()[2])) for xyz, _ in spheres)  # along z
    assert offsets == [0.06, 0.06] and {r for _, r in spheres} == {0.09}
    kinds = sorted(k for _, k, _, _ in collision_shapes(arm, 4))
    assert kinds == ["Cylinder", "Sphere", "Sphere"]
    # the spheres sit at the elbow end, 0.06 m along link 4's z axis (the elbow's axis,
    # across the forearm): 0.06 + 0.09 m
    assert abs(collision_radius(arm, ("elbow", "wrist")) - (0.06 + 0.09)) < TOL


_URDF = """<?xml version="1.0"?>
<robot name="probe">
  <link name="base"/>
  <link name="l1">{collision}</link>
  <link name="l2"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0 1"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def _probe(tmp_path, geometry="", origin=""):
    collision = (f"<collision><origin {origin}/><geometry>{geometry}</geometry></collision>"
                 if geometry else "")
    f = tmp_path / "probe.urdf"
    f.write_text(_URDF.format(collision=collision))
    # a on j1's axis rides on the base; b, 1 m up l1, on link 1: the segment is link 1's
    return arm_from_urdf(f, "base", "l2", points={"a": "l1", "b": ("l1", [0.0, 0.0, 1.0])})


@pytest.mark.parametrize("geometry, origin, expected", [
    ('<sphere radius="0.05"/>', 'xyz="0.3 0 0.4"', 0.3 + 0.05),
    ('<sphere radius="0.05"/>', 'xyz="0 0.3 1.4"', 0.5 + 0.05),  # beyond the end b
    ('<box size="0.1 0.2 0.3"/>', 'xyz="0 0 0.5"', math.hypot(0.05, 0.1)),
    ('<cylinder radius="0.05" length="0.4"/>', 'xyz="0.2 0 0.5"', 0.2 + 0.05),
    # along the segment but past its end: the rim's far point, not the capsule's bound
    ('<cylinder radius="0.05" length="0.4"/>', 'xyz="0.2 0 1.0"', math.hypot(0.25, 0.2)),
])
def test_probe_shapes_exact(tmp_path, geometry, origin, expected):
    arm = _probe(tmp_path, geometry, origin)
    assert (arm.points["a"].link, arm.points["b"].link) == (0, 1)
    assert abs(collision_radius(arm, ("a", "b")) - expected) < TOL


def test_cylinder_across_the_segment_is_bounded_tightly(tmp_path):
    # axis along x at height 0.5, half-length 0.1, radius 0.05: the farthest rim points
    # are at sqrt(0.1^2 + 0.05^2) from the z axis
    arm = _probe(tmp_path, '<cylinder radius="0.05" length="0.2"/>',
                 'xyz="0 0 0.5" rpy="0 1.5707963267948966 0"')
    exact = math.hypot(0.1, 0.05)
    got = collision_radius(arm, ("a", "b"))
    assert exact - TOL <= got <= exact + 2 * 0.05 * math.sin(math.pi / 8192) + TOL


def test_contains_every_vertex_of_the_tiago_and_baxter_links():
    for name in ("tiago", "baxter_left"):
        arm = urdf_arm(name)
        r = collision_radius(arm, ("elbow", "wrist"))
        a, b = (np.asarray(arm.points[p].home) for p in ("elbow", "wrist"))
        link = max(arm.points["elbow"].link, arm.points["wrist"].link)
        shapes = collision_shapes(arm, link)
        assert shapes, name
        for _, kind, T, g in shapes:
            if kind == "mesh":
                v = np.asarray(g.vertices()) @ T[:3, :3].T + T[:3, 3]
                assert _segment_distance(v, a, b).max() <= r + TOL
        assert 0.02 < r < 0.3, (name, r)


@pytest.mark.parametrize("call, message", [
    (lambda: collision_radius(panda_arm(), ("elbow", "wrist")), "must be a URDF arm"),
    (lambda: collision_radius(urdf_arm("panda"), ("elbow", "hand")),
     "'hand' is not a named point of arm 'panda'"),
    (lambda: collision_radius(urdf_arm("panda"), "elbow"), "ends must be two names"),
    (lambda: collision_shapes(urdf_arm("panda"), 0), "an integer from 1 to 7"),
    (lambda: collision_shapes(urdf_arm("panda"), True), "an integer from 1 to 7"),
])
def test_bad_input(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_link_without_collision_geometry(tmp_path):
    arm = _probe(tmp_path)
    with pytest.raises(ValueError, match=r"link 1 of arm 'probe' \(after joint 'j1'\) has no "
                                         r"collision geometry in .*give the radius"):
        collision_radius(arm, ("a", "b"))


def test_on_the_base_is_refused(tmp_path):
    arm = _probe(tmp_path, '<sphere radius="0.05"/>', 'xyz="0 0 0"')
    arm2 = arm_from_urdf(arm.source, "base", "l2", points={"a": "l1", "c": ("l1", [0.5, 0, 0])})
    with pytest.raises(ValueError, match=r"on the base \(link 0\)"):
        collision_radius(arm2, ("a", "c"))
