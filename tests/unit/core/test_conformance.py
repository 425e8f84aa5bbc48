"""The conformance kit can fail: each check catches a deliberately broken plugin.

Every broken model below changes one thing of a correct model (the screw, or a global
model) the way a plugin author could get it wrong, and the test names the check of
:mod:`hipstab.testing.kit` that must report it.
"""

from __future__ import annotations

import math

import attrs
import numpy as np
import pytest

from hipstab.engines.bem import Fixed, Free, Line, NormalStress, Roller
from hipstab.local.front import resample
from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.local.model import front_segments
from hipstab.protocols import CellSegment, MeshPlan
from hipstab.testing.kit import check_global_model, check_local_model, check_remeshed
from hipstab.plugins.global_axisym.model import AxisymModel
from hipstab.plugins.screw.model import ScrewModel

FAST = dict(n_h=3, corners=False)


def _caught(model, check, **kw):
    with pytest.raises(AssertionError, match=rf"\[{check}\]"):
        check_local_model(model, **{**FAST, **kw})


def test_the_reference_models_pass():
    check_local_model(ScrewModel(), **FAST)
    check_global_model(AxisymModel())


# --- local checks ------------------------------------------------------------------------


def test_protocol_missing_member():
    @attrs.frozen
    class NoSMax:
        name = "nosmax"
        version = "0"
        h_min = 0.1
        h_max = 0.2

    with pytest.raises(AssertionError, match=r"\[protocol\].*s_max"):
        check_local_model(NoSMax())


def test_range_initial_ingrowths_not_the_bounds():
    @attrs.frozen
    class Odd(ScrewModel):
        @property
        def initial_ingrowths(self):
            return (0.05, 0.4)

    _caught(Odd(), "range")


def test_plans_fine_not_twice_default():
    @attrs.frozen
    class Fine(ScrewModel):
        def mesh_plans(self, plan="default"):
            return ScrewModel.mesh_plans(self, "default")

    _caught(Fine(), "plans")


def test_plans_do_not_follow_the_geometry():
    """The old screw: fixed h_max 0.48 mm and Table 2 ranges whatever the tooth height."""

    @attrs.frozen
    class Fixed048(ScrewModel):
        @property
        def h_max(self):
            return 0.48

        def mesh_plans(self, plan="default"):
            return tuple(MeshPlan(p.h_lo / self.tooth_height_mm * 0.5, p.h_hi / self.tooth_height_mm * 0.5,
                                  p.counts) for p in ScrewModel.mesh_plans(self, plan))

        @property
        def h_min(self):
            return 0.02

    check_local_model(Fixed048(), **FAST)          # fine at the default tooth height …
    with pytest.raises(AssertionError, match=r"\[corners\].*tooth_height_mm"):
        check_local_model(Fixed048(), n_h=3)        # … not at the corners of its ranges


def test_front_ends_b_off_the_wall():
    @attrs.frozen
    class Off(ScrewModel):
        def initial_front(self, h, n):
            f = ScrewModel.initial_front(self, h, n)
            f[-1, 0] -= 0.01
            return f

    _caught(Off(), "front-ends")


def test_outline_front_not_free():
    @attrs.frozen
    class Supported(ScrewModel):
        def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
            cell = ScrewModel.outline(self, front, wall, sigma_x, sigma_y)
            return tuple(attrs.evolve(c, bc=Roller()) if c.role == "front" else c for c in cell)

    _caught(Supported(), "outline")


def test_outline_loads_swapped():
    @attrs.frozen
    class Swapped(ScrewModel):
        def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
            return ScrewModel.outline(self, front, wall, sigma_y, sigma_x)

    _caught(Swapped(), "outline")


def test_front_nodes_one_line_front():
    """The issue's first trapezoid: the front drawn as one Line(A, B)."""

    @attrs.frozen
    class OneLine(ScrewModel):
        def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
            cell = ScrewModel.outline(self, front, wall, sigma_x, sigma_y)
            rest = tuple(c for c in cell if c.role != "front")
            return (CellSegment("AB", "front", Line(front[0], front[-1]), Free()),) + rest

    _caught(OneLine(), "front-nodes")


def test_front_nodes_chords_instead_of_arcs():
    """One segment per element, right count, but straight chords: only a curved front shows it."""

    @attrs.frozen
    class Chords(ScrewModel):
        def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
            cell = ScrewModel.outline(self, front, wall, sigma_x, sigma_y)
            rest = tuple(c for c in cell if c.role != "front")
            chords = tuple(CellSegment("AB", "front", Line(front[k], front[k + 2]), Free())
                           for k in range(0, len(front) - 2, 2))
            return chords + rest

    with pytest.raises(AssertionError, match=r"\[front-nodes\].*curved front"):
        check_local_model(Chords(), **FAST)


def test_inside_front_sags_into_the_implant():
    @attrs.frozen
    class Sag(ScrewModel):
        def initial_front(self, h, n):
            s = np.linspace(0.0, 1.0, 8 * n)
            f = ScrewModel.initial_front(self, h, 8 * n)
            chord = np.linalg.norm(f[-1] - f[0])
            f[:, 1] -= 0.6 * chord * np.sin(np.pi * s)    # dips below the flank line near B
            return resample(f, n)

    _caught(Sag(), "inside")


def test_inside_outline_crosses_itself():
    @attrs.frozen
    class Bowtie(ScrewModel):
        def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
            front = np.asarray(front, float)
            a, b = front[0], front[-1]
            c = np.array([self.half_pitch, 0.0])
            d = np.array([self.half_pitch, self.block_height_mm])
            e = np.array([1.2 * self.half_pitch, self.block_height_mm])   # E→A crosses C→D
            return front_segments(front) + (
                CellSegment("BC", "wall", Line(b, c), Roller()),
                CellSegment("CD", "side", Line(c, d), NormalStress(sigma_x)),
                CellSegment("DE", "top", Line(d, e), NormalStress(sigma_y)),
                CellSegment("EA", "symmetry", Line(e, a), Roller()))

    _caught(Bowtie(), "inside")


def test_s_max_decreasing_in_h():
    @attrs.frozen
    class Softening(ScrewModel):
        def s_max(self, h, pressure, f):
            return ScrewModel.s_max(self, h, pressure, f) * np.exp(-10.0 * np.asarray(h))

    _caught(Softening(), "s-max")


def test_s_max_accepts_a_self_locking_f():
    @attrs.frozen
    class NoReject(ScrewModel):
        def s_max(self, h, pressure, f):
            theta = self.theta
            f = np.minimum(np.asarray(f, float), 0.99 * math.tan(theta))   # silently capped
            return ScrewModel.s_max(self, h, pressure, f)

    _caught(NoReject(), "s-max")


def test_s_max_raises_without_declaring_max_coulomb_f():
    @attrs.frozen
    class Undeclared(ScrewModel):
        max_coulomb_f = math.inf

    with pytest.raises(AssertionError, match=r"\[s-max\].*raises"):
        check_local_model(Undeclared(half_angle_deg=15.0), **FAST)


def test_balance_mesh_plan_too_coarse():
    """One element per segment on a tall block: the BEM solution is far from equilibrium."""

    @attrs.frozen
    class Coarse(ScrewModel):
        def mesh_plans(self, plan="default"):
            one = (("AB", 1), ("BC", 1), ("CD", 1), ("DE", 1), ("EA", 1))
            plans = (MeshPlan(self.h_min, self.h_max, one),)
            return plans if plan == "default" else tuple(p.refined(2) for p in plans)

    check_local_model(Coarse(), solve_once=False, **FAST)   # the geometry is fine …
    _caught(Coarse(block_height_mm=3.0), "balance")          # … the solution is not


# --- global checks -----------------------------------------------------------------------


@attrs.frozen
class _Axisym(AxisymModel):
    """An axisymmetric model with one thing changed by ``change(geometry)``."""

    def broken(self, g):
        return g

    def build(self, mesh_level, implant):
        return self.broken(AxisymModel.build(self, mesh_level, implant))


def _global_caught(cls, check):
    with pytest.raises(AssertionError, match=rf"\[{check}\]"):
        check_global_model(cls())


def test_global_mesh_unmerged_nodes():
    @attrs.frozen
    class Unmerged(_Axisym):
        def broken(self, g):  # one bone element gets its own copy of a corner node
            mesh = g.mesh
            bone = np.flatnonzero(mesh.region_mask("bone"))
            el = mesh.elements.copy()
            k = bone[len(bone) // 2]
            nodes = np.vstack([mesh.nodes, mesh.nodes[el[k, 0]]])
            el[k, 0] = len(nodes) - 1
            new = attrs.evolve(mesh, nodes=nodes, elements=el)
            return attrs.evolve(g, mesh=new)

    _global_caught(Unmerged, "mesh")


def test_global_interface_normals_reversed():
    @attrs.frozen
    class Reversed(_Axisym):
        def broken(self, g):
            pairs = attrs.evolve(g.interface.pairs, normal=-g.interface.pairs.normal)
            return attrs.evolve(g, interface=attrs.evolve(g.interface, pairs=pairs))

    _global_caught(Reversed, "interface")


def test_global_interface_pairs_not_matched():
    @attrs.frozen
    class Shifted(_Axisym):
        def broken(self, g):
            stem = np.roll(g.interface.pairs.stem, 1)
            pairs = attrs.evolve(g.interface.pairs, stem=stem)
            return attrs.evolve(g, interface=attrs.evolve(g.interface, pairs=pairs))

    _global_caught(Shifted, "interface")


def test_global_surface_without_role():
    @attrs.frozen
    class NoRole(_Axisym):
        def broken(self, g):
            surfaces = dict(g.surfaces)
            s = surfaces["periosteal"]
            object.__setattr__(s, "role", "outer")     # bypass the validator, as old code would
            return attrs.evolve(g, surfaces=surfaces)

    _global_caught(NoRole, "surfaces")


def test_global_surface_normals_inward():
    @attrs.frozen
    class Inward(_Axisym):
        def broken(self, g):
            surfaces = dict(g.surfaces)
            s = surfaces["periosteal"]
            surfaces["periosteal"] = attrs.evolve(s, nodes=s.nodes[::-1], normals=-s.normals[::-1])
            return attrs.evolve(g, surfaces=surfaces)

    _global_caught(Inward, "surfaces")


def test_global_loads_unsupported():
    @attrs.frozen
    class Floating(_Axisym):
        def broken(self, g):  # the bottom support forgotten: nothing reacts the axial load
            keep = g.fixed_dofs[g.fixed_dofs % 2 == 0]
            return attrs.evolve(g, fixed_dofs=keep)

    _global_caught(Floating, "loads")


def test_global_loads_not_linear():
    @attrs.frozen
    class Offset(_Axisym):
        def loads(self, geometry, axial_N=10000.0, **unused):
            f = AxisymModel.loads(self, geometry, axial_N=axial_N)
            f[0, 1] += 1.0      # a stray constant force
            return f

    _global_caught(Offset, "loads")


def test_global_motion_drags_the_interface():
    @attrs.frozen
    class Drag(_Axisym):
        def moved(self, geometry, surface_node_displacements, node_displacements=None):
            g2 = AxisymModel.moved(self, geometry, surface_node_displacements, node_displacements)
            nodes = g2.mesh.nodes.copy()
            nodes[geometry.interface.pairs.bone[3]] += 0.01
            return attrs.evolve(g2, mesh=g2.mesh.with_nodes(nodes))

    _global_caught(Drag, "motion")


def _remesh_caught(broken, check="remesh"):
    """``broken(geometry)`` changes one thing of a correct remesh; the kit names it."""
    model = AxisymModel()
    g = model.build("coarse", M["steel"])
    r = model.remeshed(g, 3.0)
    check_remeshed(model, g, r)
    with pytest.raises(AssertionError, match=rf"\[{check}\]"):
        check_remeshed(model, g, broken(r))


def test_remesh_moves_an_interface_node():
    def broken(r):
        nodes = r.mesh.nodes.copy()
        nodes[r.interface.pairs.bone[3], 1] += 1e-9
        return attrs.evolve(r, mesh=r.mesh.with_nodes(nodes))

    _remesh_caught(broken)


def test_remesh_drops_a_support():
    _remesh_caught(lambda r: attrs.evolve(r, fixed_dofs=r.fixed_dofs[1:]))


def test_remesh_reverses_a_surface():
    def broken(r):
        s = r.surfaces["periosteal"]
        return attrs.evolve(r, surfaces={**r.surfaces, "periosteal": attrs.evolve(
            s, nodes=s.nodes[::-1], normals=-s.normals[::-1])})

    _remesh_caught(broken)


def test_fixed_is_a_wall_condition():
    """The wall helper maps the case's wall names to BEM conditions, and refuses others."""
    from hipstab.local.model import wall_condition

    assert isinstance(wall_condition("fixed"), Fixed) and isinstance(wall_condition("free"), Free)
    with pytest.raises(ValueError, match="roller, fixed, free"):
        wall_condition("glued")


# --- declared parameters and capabilities (issue 34) -----------------------------------------


def test_global_parameter_without_a_range():
    @attrs.frozen
    class Unranged(AxisymModel):
        bone_length: float = attrs.field(default=80.0, metadata={"unit": "mm", "doc": "bone length"})

    with pytest.raises(AssertionError) as err:
        check_global_model(Unranged())
    assert str(err.value) == ("global_axisym: [params] parameter(s) bone_length = 80.0 declare no range: give "
                              "param(..., gt=/ge=/lt=/le=) or param(..., unbounded=True)")


def test_global_capabilities_disagree_with_the_members():
    @attrs.frozen
    class Undeclared(AxisymModel):
        capabilities = frozenset({"remesh", "remesh_surface_size"})

    with pytest.raises(AssertionError) as err:
        check_global_model(Undeclared())
    assert str(err.value) == ("global_axisym: [capabilities] has moved(..., node_displacements=None) but "
                              "does not declare the capability 'slide_ends' (capabilities = "
                              "frozenset({'slide_ends', ...}))")


def test_global_3d_declared_for_a_2d_geometry():
    @attrs.frozen
    class Claims3D(AxisymModel):
        capabilities = AxisymModel.capabilities | {"3d"}

    with pytest.raises(AssertionError) as err:
        check_global_model(Claims3D())
    assert str(err.value) == ("global_axisym: [capabilities] build() gives a Mesh (2-D) but the model declares "
                              "the capability '3d'")
