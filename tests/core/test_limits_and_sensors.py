"""Hard stops, relief, pressure floor, flow-device limits, sensor noise and quantization."""

import dataclasses as dc

import numpy as np
from hpa_core.config import InitialParams, ScenarioConfig
from hpa_core.devices import ServoValve, Transformer
from hpa_core.plant import Plant, PlantModel
from hpa_core.sensors import Sensors


def plant(rig, sc):
    m = PlantModel.build(rig, sc)
    return m, Plant(m, m.initial_state(sc.initial), 2.5e-4)


def test_hard_stop_holds_against_the_motor(rig):
    """Drive the reach into its end stop at full valve opening: the stop holds."""
    sc = ScenarioConfig(initial=InitialParams(theta=0.0, x=0.85))
    m, p = plant(rig, sc)
    xs = []
    for _ in range(1000):
        p.advance(0.0, 1.0, 4)  # flow command far above the valve's capacity: spool saturates
        xs.append(p.y[1])
    pen = max(xs) - rig.arm.x_max
    F_max = rig.motor.D_m * rig.supply.P_s / rig.motor.r_m  # stall force of the motor
    assert 0 < pen < 3.0 * F_max / rig.stops.k_x  # impact overshoot is bounded
    rest = p.y[1] - rig.arm.x_max
    assert 0 < rest < 1.05 * F_max / rig.stops.k_x  # and at rest the stop carries the stall force
    assert abs(p.y[3]) < 1e-3
    # the stop force itself: unilateral, zero inside the travel
    assert m.stop_f(0.0, 0.6, 0.0, 0.5) == (0.0, 0.0)
    assert m.stop_f(0.0, rig.arm.x_max + 0.01, 0.0, 0.0)[1] < 0
    assert m.stop_f(0.0, rig.arm.x_max + 0.01, 0.0, -10.0)[1] == 0.0  # never pulls


def test_relief_limits_pressure(rig):
    sc = ScenarioConfig(initial=InitialParams(theta=rig.arm.theta_max + 0.01, x=0.6))
    m, p = plant(rig, sc)
    for _ in range(600):  # keep pumping the cap side at the transformer limit into the stop
        p.advance(1.0, 0.0, 4)
    assert p.y[7] <= rig.transformer.Q_max + 1e-12  # the flow source saturates
    assert p.y[4] > rig.supply.P_relief  # it rose to cracking ...
    assert p.y[4] < rig.supply.P_relief + 1.5 * rig.transformer.Q_max / rig.supply.relief_gain


def test_pressure_never_below_vapour_floor(rig):
    sc = ScenarioConfig(initial=InitialParams(theta=rig.arm.theta_min - 0.005, x=0.6))
    m, p = plant(rig, sc)
    floor = m.fluid.p_floor
    lo = np.inf
    for _ in range(600):
        p.advance(-1.0, 0.0, 4)  # suck the cap side empty against the lower stop
        lo = min(lo, p.y[4])
    assert lo >= floor
    assert p.y[4] < floor + 2e4  # and it did reach the floor


def test_transformer_lag_and_valve_orifice(rig):
    tr = Transformer(rig.transformer)
    assert tr.saturate(1.0) == rig.transformer.Q_max
    assert tr.rate(0.0, 1e-5) == 1e-5 / rig.transformer.tau
    v = ServoValve(rig.valve, rig.supply, rig.cylinder.P_T)
    # rated flow at full spool with the rated drop split over the two edges
    half = 0.5 * rig.valve.dp_rated
    q1, q2 = v.flows(1.0, rig.supply.P_s - half, rig.cylinder.P_T + half)
    assert np.isclose(q1, rig.valve.Q_rated) and np.isclose(q2, rig.valve.Q_rated)
    # the driver's inversion delivers the commanded flow at the present pressures
    u = v.spool_command(2e-5, 3e6, 4e6)
    assert np.isclose(v.flows(u, 3e6, 4e6)[0], 2e-5)
    assert v.spool_command(1.0, 3e6, 4e6) == 1.0  # saturates


def test_noise_off_is_exact_and_noise_is_reproducible(rig, quiet_rig):
    sc = ScenarioConfig()
    m = PlantModel.build(rig, sc)
    exact = m.exact_measurement(0.0, m.initial_state(sc.initial))
    assert Sensors(quiet_rig.sensors, seed=3).measure(exact) == exact
    a = [Sensors(rig.sensors, seed=7).measure(exact) for _ in range(2)]
    assert a[0] == a[1]  # same seed, same noise
    b = Sensors(rig.sensors, seed=8).measure(exact)
    assert b != a[0]
    s = Sensors(rig.sensors, seed=7)
    samples = np.array([s.measure(exact).pressures[0] for _ in range(2000)])
    assert abs(np.std(samples) - rig.sensors.noise_pressure) < 0.1 * rig.sensors.noise_pressure
    q = rig.sensors.quant_pressure
    assert np.allclose(samples / q, np.round(samples / q), atol=1e-6)


def test_quantization_only(rig):
    s = rig.sensors.exact()
    s = dc.replace(s, quant_force=0.5)
    m = PlantModel.build(rig, ScenarioConfig())
    from hpa_core.sensors import Measurement

    meas = Measurement(0.0, (0.1, 0.6), (0.0, 0.0), (1.0, 2.0, 3.0, 4.0), (1.26, -0.74))
    out = Sensors(s).measure(meas)
    assert out.F_handle == (1.5, -0.5)
    del m


def test_sensors_match_a_per_sample_numpy_reference(rig):
    """Noise drawn in blocks is the stream of one draw of 10 per sample; rounding as np.round
    (half to even) on every channel, including ties, huge and non-finite values; params
    replaced mid-run (SimulatedRig.rebuild) take effect on the next sample."""
    from hpa_core.sensors import Measurement

    p = rig.sensors
    rng, s = np.random.default_rng(11), Sensors(p, seed=11)
    vals = np.random.default_rng(2).normal(size=(700, 10)) * [1, 1, 1, 1, 1e6, 1e6, 1e6, 1e6, 50, 50]
    vals[450, 8], vals[451, 9] = 1.25, -0.75  # ties (x/step = 2.5, -1.5) once noise is off
    vals[6, 4], vals[7, 4], vals[8, 9] = 1e300, np.inf, np.nan
    for k, v in enumerate(vals):
        if k == 400:
            p = dc.replace(p, noise_force=0.0, quant_force=0.5, quant_pressure=0.0)
            s.params = p
        f = v.tolist()
        out = s.measure(Measurement(0.0, (f[0], f[1]), (f[2], f[3]), tuple(f[4:8]), (f[8], f[9])))
        n = rng.standard_normal(10)
        rms = np.array([p.noise_theta, p.noise_x, p.noise_theta_dot, p.noise_x_dot,
                        *[p.noise_pressure] * 4, p.noise_force, p.noise_force])
        step = np.array([p.quant_theta, p.quant_x, 0, 0, *[p.quant_pressure] * 4,
                         p.quant_force, p.quant_force])
        x = np.where(rms > 0, v + rms * n, v)
        with np.errstate(invalid="ignore", over="ignore"):
            want = np.where(step > 0, np.round(x / np.where(step > 0, step, 1)) * step, x)
        got = np.array([*out.q, *out.qd, *out.pressures, *out.F_handle])
        assert np.array_equal(got, want, equal_nan=True), (k, got, want)
        assert all(type(g) is float for g in (*out.q, *out.pressures, *out.F_handle))
        if k in (450, 451):
            assert out.F_handle[k - 450] == (1.0, -1.0)[k - 450]  # half to even
