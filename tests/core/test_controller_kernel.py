"""The compiled controller step and storage function (hpa_core.controller_kernel) against the reference.

The readable :meth:`VirtualCoordinationController.step_reference` drives the closed loop; a
compiled twin gets the same measurement and F_guide every sample, and every output field
must agree to ``REL`` = 1e-12 relative. In practice every field is bit for bit the same here
except W and W_fluid, ≤ 6e-15 relative: the reference evaluates W (30) with numpy, whose
vectorised ``power`` and ``expm1`` (SIMD on this CPU) and pairwise summation differ from
libm's scalar functions and a running sum by an ulp or two per term; every term of the
quadrature has the sign of P̃, so nothing cancels and the relative error stays at round-off.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest
from hpa_core.control_loop import LoopStep
from hpa_core.controller import ControllerOutput, VirtualCoordinationController
from hpa_core.fluid import Fluid, natural_storage
from hpa_core.guidance import GuidanceOutput
from hpa_core.kernel_index import layout
from hpa_core.records import fast_init, flat_columns, flat_fields
from hpa_core.sensors import Measurement
from hpa_core.setup_run import controller_model, load_run, make_controller, make_guidance
from hpa_core.simulator import simulate

from hpa_core import controller_kernel as ck
from hpa_core import kernels

SCENARIOS = ("amplify_sine", "amplify_sine_friction_ff", "guide_circle", "hold", "obstacle_push")
REL = 1e-12
DURATION = 0.3


def _pair(run, **kw):
    model = controller_model(run.rig, run.controller.model_error)
    dt = 1.0 / run.loop.rate
    return (VirtualCoordinationController(run.controller, model, dt, kernel="python", **kw),
            VirtualCoordinationController(run.controller, model, dt, kernel="compiled", **kw))


def _close(a: float, b: float) -> bool:
    if a == b:
        return True
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= REL * max(abs(a), abs(b))


class Twin:
    """The reference drives the loop; the compiled controller steps alongside on the same inputs."""

    def __init__(self, ref: VirtualCoordinationController, fast: VirtualCoordinationController):
        self.ref, self.fast = ref, fast
        self.samples = 0
        self.worst: dict[str, float] = {}
        self.range: dict[str, float] = {}

    def reset(self) -> None:
        self.ref.reset()
        self.fast.reset()

    def step(self, m: Measurement, F_guide=(0.0, 0.0)) -> ControllerOutput:
        a, b = self.ref.step(m, F_guide), self.fast.step(m, F_guide)
        fb = b.flat()
        for k, va in a.flat().items():
            vb = fb[k]
            assert _close(va, vb), (self.samples, k, va, vb)
            if va == va and va != vb:
                self.worst[k] = max(self.worst.get(k, 0.0), abs(va - vb) / abs(va))
            self.range[k] = max(self.range.get(k, 0.0), abs(va) if va == va else 0.0)
        self.samples += 1
        return a


def _run(run, duration=DURATION, **kw) -> Twin:
    tw = Twin(*_pair(run, **kw))
    simulate(run.rig, run.scenario, run.loop, tw, make_guidance(run), duration=duration)
    assert tw.samples == round(duration * run.loop.rate)
    assert tw.ref.F_E1_saturated_samples == tw.fast.F_E1_saturated_samples
    assert tw.ref.q_v == pytest.approx(tw.fast.q_v, rel=REL)
    assert tw.ref.qd_v == pytest.approx(tw.fast.qd_v, rel=REL)
    assert tw.ref.F_E1_hat == pytest.approx(tw.fast.F_E1_hat, rel=REL, abs=1e-300)
    return tw


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_agrees(name):
    tw = _run(load_run(name))
    # the comparison exercised the loop: motion, pressure errors, a storage function
    for k in ("qd_v_0", "qd_v_1", "P_tilde_0", "P_tilde_1", "Pd_dot_0", "W_fluid", "Q_theta"):
        assert tw.range[k] > 0.0, k
    assert tw.range["W"] > 0.0


def test_the_projection_and_its_count_agree():
    """obstacle_push drives F̂_E1 onto its bound: the count and the clipped estimate agree."""
    tw = _run(load_run("obstacle_push"), duration=1.0)
    assert tw.fast.F_E1_saturated_samples > 0


VARIANTS = {
    "no_lag_compensation": dict(lag_compensation=False),
    "no_speed_limit": dict(limit_virtual_speed=False),
    "no_gravity_compensation": dict(gravity_compensation=False),
    "friction_feedforward": dict(friction_feedforward=True),
    "slow_pd_filter": dict(pd_filter_tau=0.02, virtual_speed_fraction=0.5),
    "coupled_gains": dict(M_v=(3.0, 0.4, 0.4, 6.0), shape_gain=(40.0, 3.0, 3.0, 90.0)),
}


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_every_controller_variant_agrees(name):
    run = load_run("amplify_sine")
    run = dc.replace(run, controller=dc.replace(run.controller, **VARIANTS[name]))
    _run(run)


def test_constant_fluid_model_error_and_no_friction_agree():
    run = load_run("guide_circle")
    rig = dc.replace(run.rig, fluid=dc.replace(run.rig.fluid, model="constant"),
                     friction=dc.replace(run.rig.friction, enabled=False))
    err = dc.replace(run.controller.model_error, inertia=1.3, bulk_modulus=0.7, volumes=1.2,
                     flow_gain=0.9, transformer_lag=1.5, valve_bandwidth=0.8)
    run = dc.replace(run, rig=rig, controller=dc.replace(run.controller, model_error=err,
                                                         friction_feedforward=True))
    _run(run)


def test_without_storage_W_is_nan_in_both():
    tw = _run(load_run("amplify_sine"), duration=0.05, compute_storage=False)
    assert tw.range["W"] == 0.0 and tw.range["W_shape"] > 0.0  # W NaN (skipped), W_shape not


def test_storage_toggled_at_run_time_and_new_gains_reach_the_kernel():
    """The controller node switches W on and off and assigns new params: both kernels follow."""
    run = load_run("amplify_sine")
    ref, fast = _pair(run)
    tw = Twin(ref, fast)
    steps = {"n": 0}

    class Toggling(Twin):
        def step(self, m, F_guide=(0.0, 0.0)):
            steps["n"] += 1
            if steps["n"] == 50:
                p = dc.replace(ref.params, rho=3.0, sigma=2.0 * ref.params.sigma,
                               shape_gain=(30.0, 0.0, 0.0, 70.0), lambda_p_x=2 * ref.params.lambda_p_x)
                ref.params = fast.params = p
            for c in (ref, fast):
                c.compute_storage = steps["n"] % 3 != 0
            return tw.step(m, F_guide)

    res = simulate(run.rig, run.scenario, run.loop, Toggling(ref, fast), duration=0.2)
    assert fast.params.rho == 3.0 and ck.pack(fast)[ck.CP.RHO] == 3.0
    W = res.data["ctrl_W"]
    assert np.isnan(W[2::3]).all() and np.isfinite(W[::3][1:]).all()


def test_reset_restarts_both_alike():
    run = load_run("amplify_sine")
    ref, fast = _pair(run)
    tw = Twin(ref, fast)
    m0 = Measurement(0.0, (0.0, 0.6), (0.0, 0.0), (8e5, 3e5, 3.6e6, 3.6e6), (1.0, 0.0))
    for _ in range(30):
        tw.step(m0, (0.5, -0.2))
    assert fast.qd_v != (0.0, 0.0) and fast.F_E1_hat != (0.0, 0.0)
    tw.reset()
    assert fast.q_v == fast.qd_v == fast.F_E1_hat == (0.0, 0.0)
    assert fast.F_E1_saturated_samples == 0 and not fast._S.any()
    m1 = Measurement(0.5, (0.2, 0.7), (0.3, -0.1), (9e5, 3e5, 3.0e6, 4.0e6), (0.0, 0.0))
    out = tw.step(m1)
    assert out.qd_v == (0.3, -0.1) and out.Pd_dot == (0.0, 0.0)
    for _ in range(30):
        tw.step(m1)


def test_integer_and_numpy_inputs_are_converted():
    """The kernel's signature is explicit: an int or numpy scalar is converted, not compiled anew."""
    run = load_run("hold")
    ref, fast = _pair(run)
    m = Measurement(0, (np.float64(0.1), 0.6), (0, 0), (900000, 0, 3600000, 3500000), (1, 0))
    a, b = ref.step(m, (0, 0)), fast.step(m, (np.float64(0.0), 0))
    fa, fb = a.flat(), b.flat()
    assert all(_close(fa[k], fb[k]) for k in fa) and b.t == 0
    assert len(ck.passive_step.signatures) == 1


def test_non_finite_inputs_give_the_same_outputs():
    """A NaN or infinite sample (the nodes' input gate stops them first) reaches both alike:
    the flows saturate (NaN → 0), the state goes non-finite the same way."""
    run = load_run("amplify_sine")
    ref, fast = _pair(run)
    tw = Twin(ref, fast)
    good = Measurement(0.0, (0.0, 0.6), (0.0, 0.0), (8e5, 3e5, 3.6e6, 3.6e6), (1.0, 0.0))
    for bad in (Measurement(0.001, (0.0, 0.6), (0.0, 0.0), (math.nan, 3e5, 3.6e6, 3.6e6), (1.0, 0.0)),
                Measurement(0.002, (0.0, 0.6), (math.inf, 0.0), (8e5, 3e5, 3.6e6, 3.6e6), (1.0, 0.0)),
                Measurement(0.003, (0.0, 0.6), (0.0, 0.0), (8e5, 3e5, 3.6e6, 3.6e6), (math.nan, 0.0))):
        tw.reset()
        tw.step(good)
        out = tw.step(bad)
        assert math.isfinite(out.Q_theta) and math.isfinite(out.Q_x)  # a bad number is no flow
        tw.step(good)


# ------------------------------------------------------------------ W alone ----------------
def _reference_W(fluid: Fluid, Pt, Pd, V1, V_m, P_mean) -> float:
    """The reference's _fluid_storage, written out: (30)'s two fluid terms."""
    Wth = float(fluid.W_V(Pt[0], Pd[0], panels=0))
    Wx = float(natural_storage(
        lambda r: fluid.beta(P_mean + 0.5 * r) + fluid.beta(P_mean - 0.5 * r), Pt[1], Pd[1], 0))
    return V1 * Wth + V_m * Wx


@pytest.mark.parametrize("model", ["entrained_air", "constant"])
def test_storage_function_agrees_over_the_pressure_range(rig, model):
    """Random P̃, P_d over the rig's range, down to the vapour floor, both fluid models."""
    fp = dc.replace(rig.fluid, model=model)
    fluid, F = Fluid(fp), ck.pack_fluid(fp)
    rng = np.random.default_rng(7)
    floor = fluid.p_floor
    worst = 0.0
    for _ in range(2000):
        Pd = (rng.uniform(floor, 2e7), rng.uniform(-1.5e7, 1.5e7))
        Pt = (rng.uniform(floor, 2e7) - Pd[0], rng.normal() * 10.0 ** rng.uniform(1, 6.5))
        P_mean = rng.uniform(0.5e6, 1.5e7)
        V1, Vm = rng.uniform(1e-5, 1e-3), rng.uniform(1e-6, 1e-4)
        ref = _reference_W(fluid, Pt, Pd, V1, Vm, P_mean)
        fast = ck.fluid_storage(F, Pt[0], Pd[0], Pt[1], Pd[1], V1, Vm, P_mean)
        assert ref > 0.0
        worst = max(worst, abs(fast - ref) / ref)
    assert worst < REL, worst


def test_storage_function_matches_the_constant_beta_closed_form(rig):
    """An independent check of the kernel's quadrature: W_V = β (exp(P̃/β) − 1) − P̃."""
    fp = dc.replace(rig.fluid, model="constant")
    F, b = ck.pack_fluid(fp), fp.beta_const
    for Pt in (-3e6, -1e4, 1.0, 2e5, 8e6):
        exact = b * math.expm1(Pt / b) - Pt
        # the motor side sees β_e = 2β: W_V(P̃; 2β)
        exact_x = 2 * b * math.expm1(Pt / (2 * b)) - Pt
        assert ck.fluid_storage(F, Pt, 1e6, 0.0, 0.0, 1.0, 1.0, 1e6) == pytest.approx(exact, rel=1e-10)
        assert ck.fluid_storage(F, 0.0, 0.0, Pt, 1e6, 1.0, 1.0, 1e6) == pytest.approx(exact_x, rel=1e-10)


# ------------------------------------------------------------------ plumbing ---------------
@pytest.mark.parametrize("cls", [ControllerOutput, Measurement, LoopStep, GuidanceOutput])
def test_fast_init_builds_the_dataclass_record(cls):
    """The records made every sample (fast_init) equal what the dataclass __init__ makes."""
    flds = dc.fields(cls)
    vals = [(float(i), -0.5 * i) for i in range(len(flds))]
    # the same fields, with the dataclass-generated __init__
    plain = dc.dataclass(frozen=True)(type(cls.__name__, (), {
        "__annotations__": {f.name: f.type for f in flds},
        **{f.name: f.default for f in flds if f.default is not dc.MISSING}}))
    a, ref = cls(*vals), plain(*vals)
    assert vars(a) == vars(ref) and list(vars(a)) == [f.name for f in flds]
    assert repr(a) == repr(ref) and hash(a) == hash(ref)
    assert a == cls(**{f.name: v for f, v in zip(flds, vals, strict=True)})
    first = flds[0].name
    assert getattr(dc.replace(a, **{first: 7.0}), first) == 7.0
    with pytest.raises(dc.FrozenInstanceError):
        setattr(a, first, 0.0)
    n_required = sum(f.default is dc.MISSING for f in flds)
    with pytest.raises(TypeError):
        cls(*vals[:n_required - 1])
    short = cls(*vals[:n_required])  # ControllerOutput: the trailing pairs default to (0.0, 0.0)
    assert vars(short) == vars(plain(*vals[:n_required]))


def test_fast_init_refuses_what_it_cannot_copy():
    @dc.dataclass(frozen=True)
    class Hooked:
        x: float

        def __post_init__(self):
            pass

    @dc.dataclass(frozen=True)
    class Factory:
        x: list = dc.field(default_factory=list)

    for cls in (Hooked, Factory):
        with pytest.raises(TypeError, match="fast_init"):
            fast_init(cls)


def test_flat_columns_are_the_stacked_flat_records():
    recs = [ControllerOutput(0.001 * k, 1.0 * k, -k, *[(k, 2.0 * k)] * 11, 3.0, 4.0, 5.0)
            for k in range(5)]
    cols = flat_columns(recs, "ctrl_")
    rows = [flat_fields(r) for r in recs]
    assert list(cols) == ["ctrl_" + k for k in rows[0]]
    for k in rows[0]:
        want = np.asarray([r[k] for r in rows])
        assert cols["ctrl_" + k].dtype == want.dtype
        assert np.array_equal(cols["ctrl_" + k], want, equal_nan=True)
    assert flat_columns([]) == {}


def test_chunked_logs_join_to_the_whole_columns():
    """More rows than records.CHUNK: the chunks join to np.asarray of each column's values."""
    from hpa_core import records

    n = 2 * records.CHUNK + 17
    recs = [ControllerOutput(0.001 * k, 1.0 * k, -1.0 * k, *[(k * 0.5, 2.0 * k)] * 11,
                             3.0, 4.0, math.nan) for k in range(n)]
    cols = flat_columns(recs)
    for k in recs[0].flat():
        want = np.asarray([r.flat()[k] for r in recs])
        assert cols[k].dtype == want.dtype and np.array_equal(cols[k], want, equal_nan=True), k
    rows = records.RowLog(("a", "b"))
    for k in range(n):
        rows.append((float(k), -k))
    c = rows.columns("x_")
    assert c["x_a"].tolist() == list(map(float, range(n))) and c["x_b"].dtype == np.int64
    bad = records.RowLog(("a", "b"))
    bad.append((1.0,))
    with pytest.raises(ValueError, match="1 values in a row for 2 keys"):
        bad.columns()


def test_record_log_of_a_one_field_record():
    @dc.dataclass(frozen=True)
    class One:
        v: tuple

    cols = flat_columns([One((1.0, 2.0)), One((3.0, 4.0))])
    assert list(cols) == ["v_0", "v_1"] and cols["v_1"].tolist() == [2.0, 4.0]


def test_simulate_logs_every_output_field_of_every_sample():
    run = load_run("guide_circle")
    outs: list[ControllerOutput] = []

    class Keeping:
        def __init__(self, c):
            self.c = c

        def reset(self):
            self.c.reset()

        def step(self, m, F_guide=(0.0, 0.0)):
            outs.append(self.c.step(m, F_guide))
            return outs[-1]

    res = simulate(run.rig, run.scenario, run.loop, Keeping(make_controller(run)), make_guidance(run),
                   duration=0.05)
    assert len(outs) == 50 and any(k.startswith("guide_") for k in res.data)
    for k in outs[0].flat():
        want = np.asarray([o.flat()[k] for o in outs])
        got = res.data["ctrl_" + k]
        assert got.dtype == want.dtype and np.array_equal(got, want, equal_nan=True), k


def test_kernel_switch(monkeypatch):
    run = load_run("hold")
    monkeypatch.setenv("HPA_KERNEL", "python")
    assert _pair(run)[0].kernel == "python"
    c = VirtualCoordinationController(run.controller, run.rig, 1e-3)
    assert c.kernel == "python" and c._S is None
    monkeypatch.setenv("HPA_KERNEL", "fortran")
    with pytest.raises(ValueError, match="controller kernel 'fortran' .*HPA_KERNEL"):
        VirtualCoordinationController(run.controller, run.rig, 1e-3)
    monkeypatch.delenv("HPA_KERNEL")
    assert VirtualCoordinationController(run.controller, run.rig, 1e-3).kernel == "compiled"
    monkeypatch.setenv("HPA_PLANT_KERNEL", "python")  # the plant's own switch: the plant only
    assert kernels.choose(None, "plant kernel", "HPA_PLANT_KERNEL") == "python"
    assert kernels.choose() == "compiled"


def test_reference_step_needs_the_python_kernel():
    ref, fast = _pair(load_run("hold"))
    m = Measurement(0.0, (0.0, 0.6), (0.0, 0.0), (8e5, 3e5, 3.6e6, 3.6e6), (1.0, 0.0))
    ref.step_reference(m)
    with pytest.raises(RuntimeError, match="kernel='python'"):
        fast.step_reference(m)


def test_packed_indices_follow_the_names():
    """The indices are generated from the name lists (hpa_core.kernel_index), and pack() puts
    each value at its name's index."""
    names = ck._NAMES
    assert [m.name for m in ck.CP] == [n.upper() for n in names]
    assert [int(m) for m in ck.CP] == list(range(ck.N_PAR))
    assert [int(m) for m in ck.CS] == list(range(ck.N_STATE)) and len(ck._STATE) == ck.N_STATE
    assert names[ck.GAINS_START] == "rho" and names[ck.N_FLUID] == "I_0"
    ctrl = _pair(load_run("amplify_sine"))[1]
    C = ck.pack(ctrl)
    p = ctrl.params
    assert C[ck.CP.RHO] == p.rho and C[ck.CP.SIGMA] == p.sigma and C[ck.CP.DT] == ctrl.dt
    assert list(C[ck.CP.MV_0:ck.CP.MV_3 + 1]) == list(p.M_v)
    assert C[ck.CP.BETA_CONST] == ctrl.model.fluid.beta_const
    assert C[ck.CP.FRICTION_FEEDFORWARD] == (1.0 if p.friction_feedforward else 0.0)
    assert C[ck.CP.I_0] == ctrl.arm.arm.I_0 and C[ck.CP.A_2] == ctrl.act.cylinder.params.A_2
    with pytest.raises(ValueError, match="repeated names"):
        layout("Bad", ("a", "A"))
