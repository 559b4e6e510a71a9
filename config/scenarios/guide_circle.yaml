# PVFC guidance (equations.md §4; the paper's Figs. 8-9 analog). The operator only supplies
# energy: the hand pushes along the current tip velocity (never steering), and the passive
# velocity field controller turns that energy into motion along the circle of
# config/guidance.yaml. The tip starts off the circle with a small velocity.
/**:
  ros__parameters:
    loop:
      rate: 1000.0
      duration: 10.0
      controller: passive
      guidance: true
    scenario:
      name: guide_circle
      description: operator pushes along the tip velocity; PVFC converges to and circulates the circle
      sim:
        substeps: 4
        seed: 3
        sensor_delay: 0
      initial:
        theta: 0.17        # rad: the circle centre's pitch
        x: 0.80            # m: tip 0.15 m from the centre, 0.05 m outside the circle
        theta_dot: 0.05    # rad/s: small initial motion (tip 0.04 m/s) so there is a velocity to push along
        x_dot: 0.0
      operator:
        model: impedance
        intent: push_along_velocity
        push_force: 1.5    # N along the tip velocity (x (rho + 1) = 12 N: just above the Coulomb friction)
        force_limit: 40.0  # N
        start_time: 0.0
    guidance:
      enabled_pvfc: true
      enabled_obstacles: false
      # The flywheel starts with the energy of the field at the design speed (beta = 1):
      # with matched, beta_0 ~ 0.2 and the PVFC force (~ 2 gamma E_bar beta M_L (beta V - V_L))
      # is too weak against the reach motor's Coulomb friction (7.5 N at the tip) to steer.
      flywheel_init: charged
      # 1/s = 4 gamma E_bar: twice the top of the parameters.md range (2 to 10). On the paper's
      # rig (M_v = diag(3, 6)) the PVFC force scales with gamma; at 10 it loses against the
      # reach motor's Coulomb friction: radial error 13.9 mm RMS (25.8 max) over 10 s; 15: 8.1
      # (16.1); 20: 5.9 (11.5); 40: 2.8 (5.4), with the coordination error rising 0.0033 ->
      # 0.0038 rad/s. Friction feed-forward (13.8 mm) and E_bar_factor 2 or 3 (13.9, 14.0 mm)
      # do not help (docs/guidance.md, "Guiding on the paper's rig")
      gamma_rate: 20.0
