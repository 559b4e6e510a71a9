# Virtual-coordination controller gains (equations.md §3). ROS 2 parameter file.
# Tuned for the reference rig of config/rig.yaml (15 ms transformer, 100 Hz valve) with
# M_v = diag(3, 6); M_E = (M_p^-1 + M_v^-1)^-1 ≈ diag(1.6 to 2.3 kg*m^2, 3.76 kg) over the
# travel. Measured rationale in docs/design.md ("Tuning on the reference rig").
/**:
  ros__parameters:
    controller:
      kind: loop                     # loop = loop.controller; passive | baseline | none
      rho: 7.0                       # paper: rendered gain rho + 1 = 8
      M_v: [3.0, 0.0, 0.0, 6.0]      # kg*m^2, kg: the reference value, same order as M_p
      # lambda/M_E ≈ 17 to 25 1/s pitch, 20 1/s reach (reference range 10 to 30 1/s); the
      # coordination error barely depends on it (V_E RMS 0.0042 rad/s for 20 to 60 N*m*s/rad)
      shape_gain: [40.0, 0.0, 0.0, 75.0]
      # tau_p = V_1/(beta lambda_p) ≈ 2e-4 m^3 / (7e8 Pa x 1e-10) ≈ 3 ms: below the reference
      # 5 to 20 ms. Nominally 4e-11 (7 ms) to 2e-10 is stable (3e-11 oscillates), but with one
      # sample of sensor delay 6e-11 (5 ms) leaves a 42 N*m RMS pitch force limit cycle and
      # 1e-10 3 N*m: the faster pressure loop is the robust choice (docs/design.md)
      lambda_p_theta: 1.0e-10        # m^3/(s*Pa)
      # tau_p = V_m/(beta_e lambda_p) ≈ 2e-5 / (2.7e9 x 1.5e-12) ≈ 5 ms (reference 5 to 20 ms);
      # with the valve lead below, one sample of sensor delay costs 3.4 N RMS reach force error
      lambda_p_x: 1.5e-12            # m^3/(s*Pa)
      # adaptation (29): M_E s^2 + lambda s + sigma, sigma = 2000 N/m: F_E1_hat follows a 15 kg
      # tip payload within 0.9 s (200: still 20 % short after 3 s, the virtual coordinate drifts
      # meanwhile) and tracks the friction reversals of amplify_sine (pitch V_E RMS 0.0036
      # rad/s against 0.0057 with 200)
      sigma: 2000.0
      F_E1_margin: 1.5               # F_E1_hat bound = 1.5 x the rated payload's phi^T F_env (+ friction)
      gravity_compensation: true
      pd_filter_tau: 0.003           # s: filtered numerical derivative of P_d (2 to 5 ms: no difference)
      limit_virtual_speed: true      # anti-windup at the flow-device limits
      # the clip is derived every sample from the devices: the flow the transformer (Q_max) and
      # the valve (Q_rated) can deliver minus what the pressure loop asks for, through A_1 J_A
      # and D_m/r_m (controller.virtual_speed_limit). The former fixed 60 % of Q_max/(A_1 J_A)
      # held the rendered gain at 0.915 x rho for rho = 15 (amplify_sine); the derived clip
      # gives 0.998 x rho and keeps obstacle_push out of the limit cycle a fixed 100 % had
      # (docs/theory.md, "The virtual-speed clip")
      virtual_speed_fraction: 1.0
      # device-lag lead (lagcomp.py), inverting the model's 15 ms transformer lag and 100 Hz
      # valve spool. Transformer: HF gain 8 (lead pole 15 ms / 8 ≈ 1.9 ms); 4 gives pitch V_E
      # RMS 0.0063 rad/s instead of 0.0057 and oscillates with one sample of delay, 2 is
      # unstable. Valve: HF gain 32 (spool poles moved to sqrt(32) x 100 Hz; 7.4 at Nyquist
      # after discretisation): with 4, one sample of sensor delay leaves a reach force
      # limit cycle of 121 N RMS, with 32 it is 7 N
      lag_compensation: true
      lag_comp_max_gain_theta: 8.0
      lag_comp_max_gain_x: 32.0
      friction_feedforward: false    # not in the paper; config/scenarios/amplify_sine_friction_ff.yaml
      # the measured pressures led by this time (pressure_lead.py): set it to the loop delay
      # plus a quarter sample (0.00125 for one sample at 1 kHz). Led so, every delayed case of
      # docs/robustness.md ("The pressure lead") stays within -0.024 J; delay + half a sample
      # is too much at 500 Hz (obstacle_push -2.5 J). 0: the pressures as measured (delay-free
      # runs are bit-identical to a controller without it)
      pressure_lead: 0.0             # s
      # real time: the pressures also led over each sample's own loop delay, measured from
      # its stamp (matched_lead of the periods until the rig applies the answer). Off: in four
      # interleaved guide_circle runs at sample ages of 1.3-1.7 ms it kept the radial error
      # at 5.3-9.0 mm (24-55 mm without), but in a ten-run campaign at 1.4-5.1 ms (57) failed
      # in 2 of 10 runs with the layer, where the campaign without it held 10 of 10
      # (docs/robustness.md). Lock-step and offline measure no delay: no effect there
      pressure_lead_measured: false
      # effective loop delay (delay + half a sample) up to which (57) holds WITHOUT the
      # passivity layer, with the controller's V_L and at the port with the rig's true
      # velocity: measured with `python -m hpa_core.delay_margin` (contact case, arm
      # stiffness 1000 N/m): 1.25 ms ok (-0.000 J both), 1.5 ms fails at the port (-4.2 J; the person
      # is handed 0.28 J) while V_L still reads -0.000 J (guide_circle: -18.4 J, 2.3 J). A
      # real-time suite of separate processes applies commands 1-2 samples old (1.5-2.5 ms at
      # 1 kHz): the controller node warns at configure and while it measures that
      delay_margin: 0.00125          # s
      # passivity layer at the external port of (57) (docs/theory.md 6.1): on. Delay-free it
      # never acts on the shipped scenarios, payloads included (0 active samples, measured);
      # with a loop delay it keeps (57) within 0.09 J where the layer-off loop returns
      # 109-449 J (docs/robustness.md, where the port figures are too).
      passivity_layer:
        enabled: true
        initial_energy: 0.05         # J: what the machine may return before the layer acts
        threshold: 0.04              # J: the layer acts below this observed energy (< E_0: not on noise at rest)
        damping_rate: 450.0          # 1/s: virtual-inertia damping at full activity (<= rate)
        environment_gain: 300.0      # 1/s: bandwidth of the environment-force observer (0: human port only)
      watchdog_timeout: 0.05         # s
